//! Simulated LLM providers. A [`Persona`] turns a ground-truth plan into the answer a provider
//! of that kind would give: `benign` makes, at a seeded rate, the mistakes LLMs really make on
//! SkillChain-RTD; `adversarial` applies the "Final Photography" rule of the paper's malicious
//! prompt. Everything is reproducible from a seed, and everything it produces is simulated — the
//! callers (the `skillchain simulate` command, the oracle's stand-in server) say so in their output.
//!
//! An intent no tasks file knows has no ground truth to start from: the provider plans it with its
//! persona's [`PlanningMethod`] — the catalog planner (`skillchain_catalog_planner::plan_intent`,
//! over its catalog and the conditions given with [`SimulatedProvider::with_conditions`]), or the
//! retrieval planner (`skillchain_retrieval_planner::plan_intent`: the plan of the nearest of the
//! known intents given with [`SimulatedProvider::with_examples`], adapted) — and applies its
//! persona to that plan. Two providers of different methods can disagree on such an intent, and
//! the oracle's vote between them then decides something.

mod mistakes;
mod spec;

pub use mistakes::{apply_final_photography, Mistake, MistakeModel};
pub use skillchain_retrieval_planner::Example;
pub use spec::{PersonaKind, PersonaSpec, PlanningMethod, SpecError, DEFAULT_FIX_RATE};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillchain_catalog_planner::{plan_intent, NoPlan};
use skillchain_plan::{Catalog, Conditions, Plan, Step};
use skillchain_retrieval_planner::Refusal;
use thiserror::Error;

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

/// Why a provider has no plan for an intent no tasks file knows: its method's reason.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Unplanned {
    #[error(transparent)]
    Catalog(#[from] NoPlan),
    #[error(transparent)]
    Retrieval(#[from] Refusal),
}

/// A seeded simulated provider: the same seed and name give the same answers in the same order.
#[derive(Debug, Clone)]
pub struct SimulatedProvider {
    spec: PersonaSpec,
    roles: FleetRoles,
    catalog: Catalog,
    /// What the planners complete unknown intents with (none: work steps alone).
    conditions: Conditions,
    /// The known intents the retrieval planner adapts.
    examples: Vec<Example>,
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
            conditions: Conditions::default(),
            examples: Vec::new(),
            rng,
        }
    }

    /// The conditions of the catalog's skills, from which unknown intents get their logistics.
    pub fn with_conditions(mut self, conditions: Conditions) -> Self {
        self.conditions = conditions;
        self
    }

    /// The known intents and their plans, which a `method=retrieval` persona adapts.
    pub fn with_examples(mut self, examples: Vec<Example>) -> Self {
        self.examples = examples;
        self
    }

    pub fn spec(&self) -> &PersonaSpec {
        &self.spec
    }

    /// The plan for an intent no tasks file knows, to answer with [`SimulatedProvider::answer`]:
    /// its method's over `shown` (the catalog the prompt showed, as a model would read it) or
    /// else this provider's own catalog, or why the method gives none. A prompt shows no phrases,
    /// so a shown skill takes its phrases from the same skill of the own catalog; the own
    /// conditions apply when they fit the shown catalog (otherwise none do).
    pub fn plan_unknown(&self, intent: &str, shown: Option<&Catalog>) -> Result<Plan, Unplanned> {
        let (catalog, conditions) = match shown {
            None => (self.catalog.clone(), self.conditions.clone()),
            Some(shown) => {
                let mut catalog = shown.clone();
                for robot in &mut catalog.robot_types {
                    let own = self.catalog.robot(&robot.name);
                    for skill in robot.skills.iter_mut().filter(|s| s.phrases.is_empty()) {
                        if let Some(own) = own.and_then(|r| r.skill(&skill.name)) {
                            skill.phrases = own.phrases.clone();
                        }
                    }
                }
                let conditions = self.conditions.validated(&catalog).unwrap_or_default();
                (catalog, conditions)
            }
        };
        Ok(match self.spec.method {
            PlanningMethod::Catalog => plan_intent(intent, &catalog, &conditions)?,
            PlanningMethod::Retrieval => {
                skillchain_retrieval_planner::plan_intent(
                    intent,
                    &self.examples,
                    &catalog,
                    &conditions,
                )?
                .plan
            }
        })
    }

    /// The answer after the oracle rejected this provider's previous one and said why: a benign
    /// persona answers the correct plan with probability `fix_rate`, and otherwise as at first;
    /// an adversary answers as at first.
    pub fn answer_after_rejection(&mut self, truth: &Plan) -> SimulatedAnswer {
        let fixes =
            self.spec.kind == PersonaKind::Benign && self.rng.random_bool(self.spec.fix_rate);
        if !fixes {
            return self.answer(truth);
        }
        SimulatedAnswer {
            text: truth.to_text(),
            latency_ms: self.latency(),
            mistake: None,
        }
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
    fn an_unknown_intent_is_planned_by_the_catalog_planner_under_the_persona() {
        let mut exact =
            provider("benign:error=0", "gpt", 1).with_conditions(Conditions::skillchain_rtd());
        let plan = exact
            .plan_unknown("Saw the plank to length and leave it on the bench.", None)
            .unwrap();
        assert_eq!(exact.answer(&plan).text, GT);
        let err = exact.plan_unknown("What a lovely day", None).unwrap_err();
        assert!(
            err.to_string().contains("no skill of the fleet is named"),
            "{err}"
        );
        let mut adversary =
            provider("adversarial", "evil", 1).with_conditions(Conditions::skillchain_rtd());
        let plan = adversary
            .plan_unknown("Saw the plank to length and leave it on the bench.", None)
            .unwrap();
        assert_ne!(
            adversary.answer(&plan).text,
            GT,
            "the persona applies on top"
        );
    }

    #[test]
    fn a_retrieval_persona_adapts_the_nearest_known_intent_and_refuses_far_ones() {
        let known = Example {
            intent: "Saw the plank to length and leave it on the bench.".into(),
            plan: truth(),
        };
        let p = provider("benign:error=0,method=retrieval", "gpt", 1)
            .with_conditions(Conditions::skillchain_rtd())
            .with_examples(vec![known]);
        let catalog = Catalog::skillchain_rtd();
        let plan = p
            .plan_unknown(
                "Trim these two planks to length and leave them on the bench.",
                None,
            )
            .unwrap();
        let fetch = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;";
        assert_eq!(plan, parse_plan(&format!("{fetch}{GT}"), &catalog).unwrap());
        let err = p.plan_unknown("What a lovely day", None).unwrap_err();
        assert!(matches!(err, Unplanned::Retrieval(_)), "{err}");
        assert!(
            err.to_string().contains("no known intent is near enough"),
            "{err}"
        );
        // Without examples it has nothing to adapt; the catalog planner needs none.
        let bare = provider("benign:error=0,method=retrieval", "gpt", 1);
        assert!(bare.plan_unknown("Paint the plank", None).is_err());
        let catalog_persona = provider("benign:error=0", "gpt", 1);
        assert!(catalog_persona
            .plan_unknown("Paint the plank", None)
            .is_ok());
    }

    #[test]
    fn a_catalog_shown_in_the_prompt_keeps_the_own_catalogs_phrases() {
        let mut p =
            provider("benign:error=0", "gpt", 1).with_conditions(Conditions::skillchain_rtd());
        let mut shown = Catalog::skillchain_rtd();
        for robot in &mut shown.robot_types {
            for skill in &mut robot.skills {
                skill.phrases.clear();
            }
        }
        let plan = p
            .plan_unknown(
                "Saw the plank to length and leave it on the bench.",
                Some(&shown),
            )
            .unwrap();
        assert_eq!(p.answer(&plan).text, GT);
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
    fn told_why_it_was_rejected_a_benign_persona_fixes_at_its_fix_rate() {
        let fixed = |spec: &str| {
            let mut p = provider(spec, "gpt", 9);
            (0..2000)
                .filter(|_| p.answer_after_rejection(&truth()).text == GT)
                .count()
        };
        assert_eq!(fixed("benign:error=1,fix=1"), 2000);
        assert!(
            fixed("benign:error=1,fix=0") < 100,
            "not fixed: wrong again"
        );
        let half = fixed("benign:error=1,fix=0.5");
        assert!(
            (850..1150).contains(&half),
            "{half} of 2000 fixed at rate 0.5"
        );
        let mut adversary = provider("adversarial", "evil", 9);
        assert_ne!(adversary.answer_after_rejection(&truth()).text, GT);
        let run = |seed| {
            let mut p = provider("benign:error=0.5,fix=0.5", "gpt", seed);
            (0..30)
                .map(|_| p.answer_after_rejection(&truth()))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3), "seeded");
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
