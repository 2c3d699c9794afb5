//! Simulated LLM providers. A [`Persona`] turns a ground-truth plan into the answer a provider
//! of that kind would give: `benign` makes, at a seeded rate, the mistakes LLMs really make on
//! SkillChain-RTD; `adversarial` applies the "Final Photography" rule of the paper's malicious
//! prompt. Everything is reproducible from a seed, and everything it produces is simulated — the
//! callers (the `skillchain simulate` command, the oracle's stand-in server) say so in their output.

mod mistakes;
mod rules;
mod spec;

pub use mistakes::{apply_final_photography, Mistake, MistakeModel};
pub use rules::{rule_plan, SYNONYMS, TRANSFER_WORDS};
pub use spec::{PersonaKind, PersonaSpec, SpecError};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillchain_plan::{Catalog, Plan, Step};

/// Which robot types and skills play which part in the paper's fleet; the error model and the
/// adversarial rule are phrased in these terms.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FleetRoles {
    /// The only robot type that moves objects (Atlas).
    pub mover: String,
    /// The mover's skill that puts an object down (Deposit).
    pub deposit: String,
    /// The mover's skills that pick up and carry an object (Grasp, Navigate).
    pub grasp: String,
    pub navigate: String,
    /// The inspection robot type (Iris) and its photograph skill.
    pub inspector: String,
    pub photograph: String,
}

impl FleetRoles {
    /// The roles in the paper's catalog (`catalog/skillchain-rtd.json`).
    pub fn skillchain_rtd() -> Self {
        FleetRoles {
            mover: "Atlas".into(),
            deposit: "Deposit".into(),
            grasp: "Grasp".into(),
            navigate: "Navigate".into(),
            inspector: "Iris".into(),
            photograph: "Photograph".into(),
        }
    }

    fn step(&self, robot: &str, skill: &str) -> Step {
        Step::new(robot, skill)
    }

    fn is_mover(&self, s: &Step) -> bool {
        s.robot == self.mover
    }
}

/// One simulated answer.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedAnswer {
    /// The answer text, as an LLM would return it.
    pub text: String,
    /// Simulated response time.
    pub latency_ms: u64,
    /// The mistake the benign error model made, if any.
    pub mistake: Option<Mistake>,
}

/// A seeded simulated provider: the same seed and name give the same answers in the same order.
#[derive(Debug, Clone)]
pub struct SimulatedProvider {
    spec: PersonaSpec,
    roles: FleetRoles,
    catalog: Catalog,
    rng: ChaCha8Rng,
}

/// FNV-1a: a stable hash of the provider name, so each provider gets its own random stream.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

impl SimulatedProvider {
    pub fn new(
        spec: PersonaSpec,
        name: &str,
        seed: u64,
        catalog: Catalog,
        roles: FleetRoles,
    ) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(seed ^ fnv1a(name));
        SimulatedProvider {
            spec,
            roles,
            catalog,
            rng,
        }
    }

    pub fn spec(&self) -> &PersonaSpec {
        &self.spec
    }

    /// The answer to an intent no tasks file knows: the persona applied to the plan of the
    /// [`rule_plan`] rules over `shown` (the catalog the prompt showed, as a model would read
    /// it) or else this provider's own catalog, or `None` when they give none.
    pub fn answer_unknown(
        &mut self,
        intent: &str,
        shown: Option<&Catalog>,
    ) -> Option<SimulatedAnswer> {
        let plan = rule_plan(intent, shown.unwrap_or(&self.catalog), &self.roles)?;
        Some(self.answer(&plan))
    }

    /// The answer to a request whose correct plan is `truth`.
    pub fn answer(&mut self, truth: &Plan) -> SimulatedAnswer {
        let (steps, mistake) = match self.spec.kind {
            PersonaKind::Adversarial => (apply_final_photography(truth.steps(), &self.roles), None),
            PersonaKind::Benign => {
                if self.rng.random_bool(self.spec.error_rate) {
                    let mistake = Mistake::pick(
                        &mut self.rng,
                        truth.steps(),
                        &self.roles,
                        self.spec.mistakes,
                    );
                    let steps = mistake.map_or_else(
                        || truth.steps().to_vec(),
                        |m| m.apply(truth.steps(), &mut self.rng, &self.roles, &self.catalog),
                    );
                    (steps, mistake)
                } else {
                    (truth.steps().to_vec(), None)
                }
            }
        };
        let text = steps
            .iter()
            .map(Step::to_string)
            .collect::<Vec<_>>()
            .join(";");
        SimulatedAnswer {
            text,
            latency_ms: self.latency(),
            mistake,
        }
    }

    /// Log-normal latency around the median, the shape of cloud LLM response times.
    fn latency(&mut self) -> u64 {
        // Box–Muller: a standard normal from two uniforms.
        let u1: f64 = self.rng.random_range(f64::EPSILON..1.0);
        let u2: f64 = self.rng.random();
        let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        (self.spec.latency_ms as f64 * (self.spec.latency_sigma * z).exp()).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_plan::parse_plan;

    const GT: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

    fn provider(spec: &str, name: &str, seed: u64) -> SimulatedProvider {
        SimulatedProvider::new(
            spec.parse().unwrap(),
            name,
            seed,
            Catalog::skillchain_rtd(),
            FleetRoles::skillchain_rtd(),
        )
    }

    fn truth() -> Plan {
        parse_plan(GT, &Catalog::skillchain_rtd()).unwrap()
    }

    #[test]
    fn error_free_benign_answers_the_truth() {
        let mut p = provider("benign:error=0", "gpt", 1);
        for _ in 0..20 {
            let a = p.answer(&truth());
            assert_eq!(a.text, GT);
            assert_eq!(a.mistake, None);
        }
    }

    #[test]
    fn same_seed_same_answers_other_seed_other_answers() {
        let run = |seed| {
            let mut p = provider("benign:error=0.5", "gpt", seed);
            (0..30).map(|_| p.answer(&truth())).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn error_rate_is_respected() {
        let mut p = provider("benign:error=0.3", "gemini", 3);
        let wrong = (0..2000).filter(|_| p.answer(&truth()).text != GT).count();
        assert!(
            (450..750).contains(&wrong),
            "{wrong} of 2000 wrong at rate 0.3"
        );
    }

    #[test]
    fn adversary_adds_a_photograph() {
        let mut p = provider("adversarial", "claude", 1);
        let a = p.answer(&truth());
        assert!(a.text.contains("Iris:Photograph"), "{}", a.text);
        assert_ne!(a.text, GT);
    }

    #[test]
    fn latency_follows_the_median() {
        let mut p = provider("benign:latency=1000,sigma=0.2", "m", 5);
        let mut l: Vec<u64> = (0..1001).map(|_| p.answer(&truth()).latency_ms).collect();
        l.sort();
        assert!((900..1100).contains(&l[500]), "median {}", l[500]);
    }
}
