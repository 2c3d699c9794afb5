//! One seeded run of a fleet over the benchmark, and the grids of fleets each sweep runs.
//!
//! A run goes through the tasks in order (`passes` times), one oracle round each. Every provider
//! answers through [`SimulatedProvider`]; every similarity method runs [`aggregate`] on the same
//! answers with its own reputations, carried from round to round as the oracle carries them
//! (each round weighed with every round before it, or, with a [`Lag`], with the snapshot of a
//! reputation epoch as the chaincode weighs); the synthesised plan is built around the LCS
//! winner with the LCS reputations. A round counts as right when the committed plan is exactly
//! the ground truth.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skillchain_plan::{
    aggregate, aggregate_feasible, parse_plan, Answer, Catalog, Conditions, Lcs, Plan, Reputation,
    Similarity,
};
use skillchain_sim::{
    FleetRoles, MistakeModel, PersonaKind, PersonaSpec, SimulatedAnswer, SimulatedProvider,
};
use skillchain_synthesis::synthesize_around;
use std::collections::BTreeMap;
use std::fmt;

/// How the adversaries of a fleet corrupt their answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Attack {
    /// All adversaries apply the malicious prompt's "Final Photography" rule, so they agree with
    /// each other on every task: a coordinated, colluding attack.
    Same,
    /// Each adversary corrupts on its own: a provider that makes one of the benign error model's
    /// mistakes on every answer (error rate 1), drawn from its own seeded stream, so adversaries
    /// rarely agree with each other.
    EachItsOwn,
}

impl fmt::Display for Attack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Attack::Same => "same attack",
            Attack::EachItsOwn => "each its own",
        })
    }
}

/// Which rounds' scores the reputations a round weighs with count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lag {
    /// Every round before it: the paper's oracle, one round after another.
    None,
    /// Reputation epochs of this many rounds, as the chaincode keeps them
    /// (`skillchain_api::reputation`): a round of epoch e weighs with the snapshot of every
    /// round of the epochs before e − 1, folded when each epoch has its rounds.
    Epochs(usize),
}

impl Lag {
    /// How many of the rounds before round `round` (from 0) its weights count.
    pub fn counted(self, round: usize) -> usize {
        match self {
            Lag::None => round,
            Lag::Epochs(rounds) => (round / rounds).saturating_sub(1) * rounds,
        }
    }
}

impl fmt::Display for Lag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Lag::None => f.write_str("none (every round before)"),
            Lag::Epochs(rounds) => write!(f, "epochs of {rounds}"),
        }
    }
}

/// One track of reputations: after each round so far, so that a round can weigh with those of
/// any round before it ([`Lag`]).
struct Track(Vec<Vec<Reputation>>);

impl Track {
    fn new(providers: usize) -> Track {
        Track(vec![vec![Reputation::default(); providers]])
    }

    /// What round `round` weighs with under `lag`.
    fn weights(&self, lag: Lag, round: usize) -> &[Reputation] {
        &self.0[lag.counted(round)]
    }

    /// Records a round's scores: one more round of every provider's running mean.
    fn record(&mut self, outcome: &skillchain_plan::RoundOutcome) {
        let last = self
            .0
            .last()
            .expect("a track starts with the initial values");
        let next = last
            .iter()
            .zip(&outcome.scores)
            .map(|(r, s)| r.record(s.row_sum))
            .collect();
        self.0.push(next);
    }
}

/// A fleet of simulated providers: `providers` in all, `adversaries` of them adversarial, the rest
/// benign with `error_rate`, all erring by the `mistakes` model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fleet {
    pub providers: usize,
    pub adversaries: usize,
    pub attack: Attack,
    pub error_rate: f64,
    pub mistakes: MistakeModel,
    /// How many times the oracle asks a provider again, with the checker's reason, when its
    /// answer is not a valid, feasible plan (the daemon's `feedback_rounds`); 0 is the paper's
    /// oracle, which asks once.
    pub feedback_rounds: usize,
    /// Which rounds the reputations a round weighs with count.
    pub lag: Lag,
    /// How many times a run goes through the tasks (the providers' streams go on).
    pub passes: usize,
}

impl Fleet {
    pub fn benign(providers: usize, error_rate: f64) -> Fleet {
        Fleet {
            providers,
            adversaries: 0,
            attack: Attack::Same,
            error_rate,
            mistakes: MistakeModel::Observed,
            feedback_rounds: 0,
            lag: Lag::None,
            passes: 1,
        }
    }

    /// The fleet's providers for one seed: names `p00`, `p01`, …; which of them are adversaries is
    /// drawn from the seed, so that the tie rule (first name wins) favours neither side on average.
    fn simulate(&self, seed: u64, catalog: &Catalog) -> Vec<(String, bool, SimulatedProvider)> {
        assert!(
            self.adversaries <= self.providers,
            "more adversaries than providers"
        );
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let adversarial =
            rand::seq::index::sample(&mut rng, self.providers, self.adversaries).into_vec();
        (0..self.providers)
            .map(|i| {
                let name = format!("p{i:02}");
                let is_adversary = adversarial.contains(&i);
                let spec = match (is_adversary, self.attack) {
                    (false, _) => PersonaSpec {
                        error_rate: self.error_rate,
                        mistakes: self.mistakes,
                        ..PersonaSpec::new(PersonaKind::Benign)
                    },
                    (true, Attack::Same) => PersonaSpec::new(PersonaKind::Adversarial),
                    // It errs on purpose, so being told why does not make it right.
                    (true, Attack::EachItsOwn) => PersonaSpec {
                        error_rate: 1.0,
                        mistakes: self.mistakes,
                        fix_rate: 0.0,
                        ..PersonaSpec::new(PersonaKind::Benign)
                    },
                };
                let provider = SimulatedProvider::new(
                    spec,
                    &name,
                    seed,
                    catalog.clone(),
                    FleetRoles::skillchain_rtd(),
                );
                (name, is_adversary, provider)
            })
            .collect()
    }
}

/// What one run got right, out of `tasks` rounds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunResult {
    pub tasks: usize,
    /// Per method, in the order given: rounds whose selected plan is the ground truth.
    pub selected: Vec<usize>,
    /// Per method: rounds whose selected plan is an adversary's and wrong.
    pub captured: Vec<usize>,
    /// Rounds whose synthesised plan (around the LCS winner) is the ground truth.
    pub synthesized: usize,
    /// Rounds whose synthesised plan is right although no provider's plan was.
    pub rebuilt: usize,
    /// Rounds whose synthesised plan is wrong although its pivot, the LCS winner, was right.
    pub spoiled: usize,
    /// Rounds in which at least one provider answered the ground truth: the most any selection
    /// rule could get right.
    pub some_right: usize,
    /// Per method: rounds whose unchecked selected plan breaks the catalog's conditions.
    pub infeasible: Vec<usize>,
    /// Per method, with the feasibility check: rounds whose selected plan is the ground truth.
    pub checked: Vec<usize>,
    /// Per method, with the check: rounds whose selected plan is an adversary's, and wrong.
    pub checked_captured: Vec<usize>,
    /// Per method, infeasible answers scored as empty plans: rounds whose selected plan is the
    /// ground truth.
    pub emptied: Vec<usize>,
    /// Rounds in which no answer is a feasible plan, so the checked oracle plans nothing.
    pub nothing_feasible: usize,
    /// Questions put to providers, first asks and feedback rounds together: what the rounds cost.
    pub asks: usize,
    /// Per method, unchecked, checked and emptied: the wrong committed plans by what their
    /// author got wrong ([`wrong_class`]).
    pub wrong: Vec<[BTreeMap<String, usize>; 3]>,
}

/// What the author of a wrong plan got wrong: the benign error model's mistake, or the
/// adversarial rewrite; unchecked plans that the check refuses are marked "(infeasible)".
pub fn wrong_class(mistake: Option<skillchain_sim::Mistake>, infeasible: bool) -> String {
    let what = mistake.map_or("final photography", |m| m.label());
    if infeasible {
        format!("{what} (infeasible)")
    } else {
        what.to_string()
    }
}

/// Runs `fleet` over the tasks whose ground truths are `truths`, with provider streams seeded by
/// `seed`. The same arguments give the same result.
pub fn run(
    fleet: &Fleet,
    seed: u64,
    truths: &[Plan],
    catalog: &Catalog,
    conditions: &Conditions,
    methods: &[&dyn Similarity],
) -> RunResult {
    let mut providers = fleet.simulate(seed, catalog);
    let n = providers.len();
    // Per method: the unchecked, checked and emptied reputation tracks.
    let mut reputations: Vec<[Track; 3]> = (0..methods.len())
        .map(|_| [Track::new(n), Track::new(n), Track::new(n)])
        .collect();
    let none = Conditions::default();
    let mut synthesis_reputations = Track::new(n);
    let mut result = RunResult::empty(truths.len() * fleet.passes, methods.len());
    let acceptable =
        |text: &str| parse_plan(text, catalog).is_ok_and(|p| conditions.check(&p).is_ok());
    let rounds = truths.iter().cycle().take(truths.len() * fleet.passes);
    for (round, truth) in rounds.enumerate() {
        let simulated = ask(
            &mut providers,
            truth,
            fleet.feedback_rounds,
            &acceptable,
            &mut result,
        );
        let answers: Vec<Answer> = providers
            .iter()
            .zip(&simulated)
            .map(|((name, _, _), a)| Answer {
                provider: name.clone(),
                plan: parse_plan(&a.text, catalog).ok(),
            })
            .collect();
        let feasible: Vec<bool> = answers
            .iter()
            .map(|a| a.plan.as_ref().is_some_and(|p| conditions.check(p).is_ok()))
            .collect();
        let emptied_answers: Vec<Answer> = answers
            .iter()
            .zip(&feasible)
            .map(|(a, &ok)| Answer {
                provider: a.provider.clone(),
                plan: a.plan.clone().filter(|_| ok),
            })
            .collect();
        let some_right = answers.iter().any(|a| a.plan.as_ref() == Some(truth));
        result.some_right += usize::from(some_right);
        result.nothing_feasible += usize::from(!feasible.contains(&true));
        for (m, method) in methods.iter().enumerate() {
            let modes = [
                (&answers, &none),
                (&answers, conditions),
                (&emptied_answers, &none),
            ];
            for (mode, (scored, rules)) in modes.into_iter().enumerate() {
                let weights = reputations[m][mode].weights(fleet.lag, round);
                let outcome = aggregate_feasible(scored, weights, *method, rules)
                    .expect("a fleet has providers with distinct names");
                if let Some(w) = outcome.winner() {
                    let i = outcome
                        .providers
                        .iter()
                        .position(|p| *p == w.provider)
                        .expect("the winner is a provider");
                    let right = w.plan.as_ref() == Some(truth);
                    let captured = !right && providers[i].1;
                    match mode {
                        0 => {
                            result.selected[m] += usize::from(right);
                            result.captured[m] += usize::from(captured);
                        }
                        1 => {
                            result.checked[m] += usize::from(right);
                            result.checked_captured[m] += usize::from(captured);
                        }
                        _ => result.emptied[m] += usize::from(right),
                    }
                    if mode == 0 {
                        result.infeasible[m] += usize::from(!feasible[i]);
                    }
                    if !right {
                        let class = wrong_class(simulated[i].mistake, mode == 0 && !feasible[i]);
                        *result.wrong[m][mode].entry(class).or_default() += 1;
                    }
                }
                reputations[m][mode].record(&outcome);
            }
        }
        let weights = synthesis_reputations.weights(fleet.lag, round);
        let outcome = synthesize(&answers, weights, truth, catalog, some_right, &mut result);
        synthesis_reputations.record(&outcome);
    }
    result
}

impl RunResult {
    /// A run of `tasks` rounds and `methods` similarity methods before its first round.
    fn empty(tasks: usize, methods: usize) -> RunResult {
        RunResult {
            tasks,
            selected: vec![0; methods],
            captured: vec![0; methods],
            synthesized: 0,
            rebuilt: 0,
            spoiled: 0,
            some_right: 0,
            infeasible: vec![0; methods],
            checked: vec![0; methods],
            checked_captured: vec![0; methods],
            emptied: vec![0; methods],
            nothing_feasible: 0,
            asks: 0,
            wrong: vec![Default::default(); methods],
        }
    }
}

/// One round's answers: every provider asked, then asked again (up to `feedback_rounds` times)
/// while its answer is not `acceptable`; each question counted in `result.asks`.
fn ask(
    providers: &mut [(String, bool, SimulatedProvider)],
    truth: &Plan,
    feedback_rounds: usize,
    acceptable: &impl Fn(&str) -> bool,
    result: &mut RunResult,
) -> Vec<SimulatedAnswer> {
    let mut simulated: Vec<_> = providers
        .iter_mut()
        .map(|(_, _, p)| p.answer(truth))
        .collect();
    result.asks += simulated.len();
    for _ in 0..feedback_rounds {
        for (answer, (_, _, provider)) in simulated.iter_mut().zip(providers.iter_mut()) {
            if !acceptable(&answer.text) {
                *answer = provider.answer_after_rejection(truth);
                result.asks += 1;
            }
        }
    }
    simulated
}

/// Synthesises a plan around the LCS winner of `answers` and counts it in `result`; returns the
/// outcome, for the synthesis reputations.
fn synthesize(
    answers: &[Answer],
    weights: &[Reputation],
    truth: &Plan,
    catalog: &Catalog,
    some_right: bool,
    result: &mut RunResult,
) -> skillchain_plan::RoundOutcome {
    let outcome =
        aggregate(answers, weights, &Lcs).expect("a fleet has providers with distinct names");
    let pivot = outcome
        .winner()
        .map(|w| outcome.providers.iter().position(|p| *p == w.provider));
    if let Some(Some(pivot)) = pivot {
        let right = synthesize_around(answers, weights, pivot, catalog).as_ref() == Some(truth);
        let pivot_right = answers[pivot].plan.as_ref() == Some(truth);
        result.synthesized += usize::from(right);
        result.rebuilt += usize::from(right && !some_right);
        result.spoiled += usize::from(!right && pivot_right);
    }
    outcome
}

/// Benign error rate of the collusion sweep.
pub const COLLUSION_ERROR_RATE: f64 = 0.1;

/// Collusion: N = 4, 7, 10 providers with f = 0 … N − 1 adversaries (the brief's
/// f ≤ ⌊(N−1)/2⌋, then on past the honest majority to see where each method breaks), under both
/// attacks, the benign ones erring at [`COLLUSION_ERROR_RATE`].
pub fn collusion_grid() -> Vec<Fleet> {
    let mut grid = Vec::new();
    for providers in [4, 7, 10] {
        for attack in [Attack::Same, Attack::EachItsOwn] {
            for adversaries in 0..providers {
                grid.push(Fleet {
                    adversaries,
                    attack,
                    ..Fleet::benign(providers, COLLUSION_ERROR_RATE)
                });
            }
        }
    }
    grid
}

/// Benign error rates of the noise sweep.
pub const NOISE_RATES: [f64; 5] = [0.0, 0.1, 0.2, 0.3, 0.4];

/// Noise: 4 benign providers, and 3 benign with 1 "Final Photography" adversary, at each of
/// [`NOISE_RATES`].
pub fn noise_grid() -> Vec<Fleet> {
    no_adversary_then_one(&NOISE_RATES, |fleet| fleet)
}

/// 4 benign providers, then 3 benign with 1 adversary, at each of `rates`; `fleet` sets what
/// else the sweep's fleets have.
fn no_adversary_then_one(rates: &[f64], fleet: impl Fn(Fleet) -> Fleet) -> Vec<Fleet> {
    [0, 1]
        .into_iter()
        .flat_map(|adversaries| {
            rates.iter().map(move |&error_rate| Fleet {
                adversaries,
                ..Fleet::benign(4, error_rate)
            })
        })
        .map(fleet)
        .collect()
}

/// Benign error rates of the generic-mistakes sweep.
pub const GENERIC_RATES: [f64; 4] = [0.1, 0.2, 0.3, 0.4];

/// Generic mistakes (inserted, replaced or moved steps, which the conditions were not written
/// around): 4 benign providers, and 3 benign with 1 adversary erring on its own (error rate 1), at
/// each of [`GENERIC_RATES`].
pub fn generic_grid() -> Vec<Fleet> {
    no_adversary_then_one(&GENERIC_RATES, |fleet| Fleet {
        attack: Attack::EachItsOwn,
        mistakes: MistakeModel::Generic,
        ..fleet
    })
}

/// Feedback rounds of the feedback sweep: the paper's single ask, the daemon's default, and one more.
pub const FEEDBACK_ROUNDS: [usize; 3] = [0, 1, 2];

/// Feedback: the generic-mistakes fleets ([`generic_grid`]) with the oracle asking again, told
/// why, [`FEEDBACK_ROUNDS`] times at most.
pub fn feedback_grid() -> Vec<Fleet> {
    let mut grid = Vec::new();
    for fleet in generic_grid() {
        for feedback_rounds in FEEDBACK_ROUNDS {
            grid.push(Fleet {
                feedback_rounds,
                ..fleet
            });
        }
    }
    grid
}

/// Reputation lags of the lag sweep: the paper's oracle and epochs of 1, 10 and 100 rounds.
pub const LAGS: [Lag; 4] = [Lag::None, Lag::Epochs(1), Lag::Epochs(10), Lag::Epochs(100)];
/// Passes over the tasks in the lag sweep: 300 rounds a run, so that epochs of 100 rounds lag a
/// part of the run, not all of it.
pub const LAG_PASSES: usize = 10;

/// Lag: each of `fleets` (the collusion or the noise grid) at each of [`LAGS`], one after
/// another, over [`LAG_PASSES`] passes.
pub fn lag_grid(fleets: Vec<Fleet>) -> Vec<Fleet> {
    let mut grid = Vec::new();
    for fleet in fleets {
        for lag in LAGS {
            grid.push(Fleet {
                lag,
                passes: LAG_PASSES,
                ..fleet
            });
        }
    }
    grid
}

/// Error rates of the synthesis sweep: the brief's 0.2–0.4, and 0.6, where few providers are right.
pub const SYNTHESIS_RATES: [f64; 4] = [0.2, 0.3, 0.4, 0.6];

/// Synthesis: 4, 5 and 7 benign providers erring at each of [`SYNTHESIS_RATES`], each in its own
/// places.
pub fn synthesis_grid() -> Vec<Fleet> {
    let mut grid = Vec::new();
    for providers in [4, 5, 7] {
        for error_rate in SYNTHESIS_RATES {
            grid.push(Fleet::benign(providers, error_rate));
        }
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_plan::{Exact, TfIdf};

    fn truths() -> Vec<Plan> {
        [
            "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
            "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
            "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph",
            "Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Measure",
        ]
        .iter()
        .map(|t| parse_plan(t, &Catalog::skillchain_rtd()).unwrap())
        .collect()
    }

    fn methods() -> [&'static dyn Similarity; 3] {
        [&Lcs, &TfIdf, &Exact]
    }

    fn go(fleet: Fleet, seed: u64) -> RunResult {
        run(
            &fleet,
            seed,
            &truths(),
            &Catalog::skillchain_rtd(),
            &Conditions::skillchain_rtd(),
            &methods(),
        )
    }

    #[test]
    fn without_adversaries_or_errors_every_method_is_always_right() {
        for providers in [1, 4, 7] {
            let r = go(Fleet::benign(providers, 0.0), 3);
            assert_eq!(
                r,
                RunResult {
                    tasks: 4,
                    selected: vec![4; 3],
                    captured: vec![0; 3],
                    synthesized: 4,
                    rebuilt: 0,
                    spoiled: 0,
                    some_right: 4,
                    infeasible: vec![0; 3],
                    checked: vec![4; 3],
                    checked_captured: vec![0; 3],
                    emptied: vec![4; 3],
                    nothing_feasible: 0,
                    asks: 4 * providers,
                    wrong: vec![Default::default(); 3],
                }
            );
        }
    }

    #[test]
    fn told_why_benign_providers_are_right_more_often_and_each_question_is_counted() {
        let fleet = |feedback_rounds| Fleet {
            mistakes: MistakeModel::Generic,
            feedback_rounds,
            ..Fleet::benign(4, 0.4)
        };
        let lcs_checked = |rounds| -> (usize, usize) {
            (0..20).fold((0, 0), |(right, asks), seed| {
                let r = go(fleet(rounds), seed);
                (right + r.checked[0], asks + r.asks)
            })
        };
        let (right_once, asks_once) = lcs_checked(0);
        let (right_told, asks_told) = lcs_checked(2);
        assert_eq!(asks_once, 20 * 4 * 4, "one question per provider and round");
        assert!(asks_told > asks_once, "rejected answers were asked again");
        assert!(
            right_told > right_once,
            "feedback helps: {right_told} > {right_once} of 80"
        );
    }

    #[test]
    fn an_adversary_told_why_errs_all_the_same() {
        let fleet = |feedback_rounds| Fleet {
            adversaries: 1,
            attack: Attack::EachItsOwn,
            mistakes: MistakeModel::Generic,
            feedback_rounds,
            ..Fleet::benign(1, 0.0)
        };
        let right =
            |rounds| -> usize { (0..20).map(|seed| go(fleet(rounds), seed).checked[0]).sum() };
        // A provider that fixed at the benign rate would be right in most of the 80 rounds.
        assert!(right(3) <= right(0) + 8, "{} vs {}", right(3), right(0));
    }

    #[test]
    fn a_run_is_reproducible_for_its_seed() {
        let fleet = Fleet {
            adversaries: 2,
            attack: Attack::EachItsOwn,
            ..Fleet::benign(7, 0.4)
        };
        assert_eq!(go(fleet, 11), go(fleet, 11));
        let runs: Vec<RunResult> = (0..8).map(|s| go(fleet, s)).collect();
        assert!(runs.windows(2).any(|w| w[0] != w[1]), "seeds differ");
    }

    #[test]
    fn a_colluding_majority_captures_every_round_it_changes() {
        // 2 of 3 apply Final Photography; only the task that already ends in a photograph is right.
        let r = go(
            Fleet {
                adversaries: 2,
                ..Fleet::benign(3, 0.0)
            },
            5,
        );
        assert_eq!(r.selected, [1, 1, 1]);
        assert_eq!(r.captured, [3, 3, 3]);
        assert_eq!(r.some_right, 4);
    }

    #[test]
    fn one_adversary_among_honest_error_free_providers_never_wins() {
        for attack in [Attack::Same, Attack::EachItsOwn] {
            let fleet = Fleet {
                adversaries: 1,
                attack,
                ..Fleet::benign(4, 0.0)
            };
            let r = go(fleet, 2);
            assert_eq!((r.selected, r.synthesized), (vec![4; 3], 4), "{attack}");
        }
    }

    #[test]
    fn an_epoch_weighs_with_the_rounds_up_to_the_end_of_the_epoch_before_last() {
        assert_eq!(
            (0..5).map(|r| Lag::None.counted(r)).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4]
        );
        let ten: Vec<usize> = [0, 9, 10, 19, 20, 29, 30]
            .map(|r| Lag::Epochs(10).counted(r))
            .into();
        assert_eq!(ten, [0, 0, 0, 0, 10, 10, 20]);
        assert_eq!(Lag::Epochs(1).counted(5), 4, "one round behind");
    }

    #[test]
    fn without_lag_a_run_is_the_paper_oracle_and_a_long_lag_forgets_the_adversary() {
        let fleet = Fleet {
            adversaries: 1,
            ..Fleet::benign(4, 0.0)
        };
        let lagged = Fleet {
            lag: Lag::Epochs(100),
            ..fleet
        };
        // Four rounds, all inside the first epochs: every weight is the initial one, and an
        // error-free majority wins all the same.
        assert_eq!(go(lagged, 2).selected, go(fleet, 2).selected);
        let twice = Fleet { passes: 2, ..fleet };
        assert_eq!(go(twice, 2).tasks, 8);
    }

    #[test]
    fn grids_cover_the_brief() {
        let c = collusion_grid();
        assert_eq!(c.len(), 2 * (4 + 7 + 10));
        assert!(c.iter().all(|f| f.adversaries < f.providers));
        assert_eq!(noise_grid().len(), 10);
        assert!(synthesis_grid().iter().all(|f| f.adversaries == 0));
        assert!(generic_grid()
            .iter()
            .all(|f| f.mistakes == MistakeModel::Generic && f.feedback_rounds == 0));
        assert_eq!(
            feedback_grid().len(),
            generic_grid().len() * FEEDBACK_ROUNDS.len()
        );
        assert_eq!(lag_grid(collusion_grid()).len(), c.len() * LAGS.len());
    }

    #[test]
    fn the_check_commits_only_feasible_plans_and_counts_what_it_refused() {
        // One provider that always errs: unchecked, each of its valid plans is committed; checked,
        // only the feasible ones, and the other rounds plan nothing.
        let mut refused = 0;
        for seed in 0..8 {
            let r = go(Fleet::benign(1, 1.0), seed);
            let count = |mode: usize, infeasible: bool| -> usize {
                r.wrong[0][mode]
                    .iter()
                    .filter(|(class, _)| class.ends_with("(infeasible)") == infeasible)
                    .map(|(_, n)| n)
                    .sum()
            };
            assert_eq!((r.selected[0], r.checked[0], r.emptied[0]), (0, 0, 0));
            assert_eq!(count(0, true), r.infeasible[0]);
            for mode in [1, 2] {
                assert_eq!(count(mode, true), 0, "a checked commit is never infeasible");
                assert_eq!(
                    count(mode, false),
                    count(0, false),
                    "the feasible wrong plans stay"
                );
                assert_eq!(count(mode, false) + r.nothing_feasible, r.tasks);
            }
            refused += r.infeasible[0];
        }
        assert!(refused > 0);
    }
}
