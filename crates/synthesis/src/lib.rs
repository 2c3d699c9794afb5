//! A consensus plan synthesised from every provider's plan, ROVER-style, instead of choosing one
//! of them: all valid plans are aligned to a pivot plan, then every position votes, weighted by
//! reputation.
//!
//! 1. **Pivot**: the plan [`aggregate`] selects (the reputation-weighted LCS winner by default).
//! 2. **Alignment**: every other valid plan is aligned to the pivot by a longest common
//!    subsequence (a star alignment: each plan against the pivot alone, so no plan's alignment
//!    depends on which other plans were given or in which order). The alignment of a plan says,
//!    for each pivot step, whether the plan keeps it (it is part of the LCS), and, for each of the
//!    `len + 1` gaps around the pivot's steps, which steps the plan puts there.
//! 3. **Vote**: for each pivot step, *keep* against *drop*; for each gap, every distinct inserted
//!    run of steps (the empty run included) against the others. Each valid plan votes once per
//!    position with the weight of its provider's reputation; the pivot votes *keep* and *empty*.
//!    The heaviest option wins. On equal weight, the pivot's own choice wins; among other options
//!    of equal weight, the run first in step order (robot, then skill). Invalid answers do not
//!    vote.
//!
//! Weights are integers, so every peer adds and compares them identically: a provider's weight is
//! its reputation in millionths, rounded down (`⌊total × 10⁴ / rounds⌋` of a reputation kept in
//! hundredths, or the initial reputation N before any round). The result depends only on the
//! multiset of (provider, plan, reputation), never on the order providers are listed in: the pivot
//! is chosen by the order-independent rule of [`aggregate`], each alignment involves only the plan
//! and the pivot, sums are exact and ties are broken without reference to position.
//!
//! The voted steps always come from valid plans, so they form a valid plan again under the
//! catalog those plans were parsed with; should the vote leave no step at all, or a plan the
//! catalog refuses (another catalog, or more than [`MAX_PLAN_STEPS`](skillchain_plan::MAX_PLAN_STEPS)
//! steps), the synthesis is the pivot plan.

use skillchain_plan::consensus::ConsensusError;
use skillchain_plan::{
    aggregate, parse_plan, Answer, Catalog, Hundredths, Plan, Reputation, Similarity, Step,
};
use std::collections::BTreeMap;

/// The synthesised plan of a round and the pivot it was built around.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Synthesis {
    /// Index (in the answers given) of the pivot: the provider [`aggregate`] selected.
    pub pivot: usize,
    /// The synthesised plan.
    pub plan: Plan,
}

/// How one plan lines up against the pivot.
struct Alignment {
    /// `kept[k]`: the plan has pivot step `k` in its LCS with the pivot.
    kept: Vec<bool>,
    /// `inserted[g]`: the plan's steps between pivot steps `g - 1` and `g` (gap `len` is the end).
    inserted: Vec<Vec<Step>>,
}

/// The LCS alignment of `plan` to `pivot`. Where several alignments are longest, a pivot step is
/// matched as early as possible, and an unmatched pivot step is passed over before an unmatched
/// step of the plan; the result depends on the two plans only.
fn align(pivot: &[Step], plan: &[Step]) -> Alignment {
    let (n, m) = (pivot.len(), plan.len());
    // suffix[i][j] = LCS length of pivot[i..] and plan[j..].
    let mut suffix = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            suffix[i][j] = if pivot[i] == plan[j] {
                suffix[i + 1][j + 1] + 1
            } else {
                suffix[i + 1][j].max(suffix[i][j + 1])
            };
        }
    }
    let mut kept = vec![false; n];
    let mut inserted = vec![Vec::new(); n + 1];
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && j < m && pivot[i] == plan[j] {
            // Matching equal heads is always part of some longest alignment.
            kept[i] = true;
            i += 1;
            j += 1;
        } else if i < n && (j == m || suffix[i + 1][j] >= suffix[i][j + 1]) {
            i += 1;
        } else {
            inserted[i].push(plan[j].clone());
            j += 1;
        }
    }
    Alignment { kept, inserted }
}

/// A provider's vote weight: its reputation in millionths, rounded down.
fn weight(reputation: &Reputation, initial: Hundredths) -> u128 {
    let value = reputation.value(initial);
    value.num * 10_000 / value.den
}

/// Among weighted options, the heaviest; on a tie the pivot's option, then the smallest.
fn vote<T: Ord + Copy>(tally: &BTreeMap<T, u128>, pivot_choice: T) -> T {
    let best = tally.values().copied().max().unwrap_or(0);
    if tally.get(&pivot_choice) == Some(&best) {
        return pivot_choice;
    }
    // BTreeMap iterates in ascending order: the first of the heaviest is the smallest.
    tally
        .iter()
        .find(|(_, w)| **w == best)
        .map(|(k, _)| *k)
        .expect("a tally has options")
}

/// Synthesises the round's plan around the answer at `pivot`, with `reputations[i]` the
/// reputation of `answers[i]`. `None` when the pivot's answer is not a valid plan.
///
/// # Panics
/// When `pivot` is out of range or the number of reputations differs from that of answers.
pub fn synthesize_around(
    answers: &[Answer],
    reputations: &[Reputation],
    pivot: usize,
    catalog: &Catalog,
) -> Option<Plan> {
    assert_eq!(
        answers.len(),
        reputations.len(),
        "one reputation per answer"
    );
    let pivot_plan = answers[pivot].plan.as_ref()?;
    let pivot_steps = pivot_plan.steps();
    let initial = Hundredths(100 * answers.len() as u64);
    let voters: Vec<(Alignment, u128)> = answers
        .iter()
        .zip(reputations)
        .filter_map(|(a, r)| {
            a.plan
                .as_ref()
                .map(|p| (align(pivot_steps, p.steps()), weight(r, initial)))
        })
        .collect();

    let mut steps = Vec::with_capacity(pivot_steps.len());
    for gap in 0..=pivot_steps.len() {
        let mut runs: BTreeMap<&[Step], u128> = BTreeMap::new();
        for (alignment, w) in &voters {
            *runs.entry(&alignment.inserted[gap]).or_insert(0) += w;
        }
        steps.extend_from_slice(vote(&runs, &[][..]));
        if let Some(step) = pivot_steps.get(gap) {
            let mut keep: BTreeMap<bool, u128> = BTreeMap::new();
            for (alignment, w) in &voters {
                *keep.entry(alignment.kept[gap]).or_insert(0) += w;
            }
            if vote(&keep, true) {
                steps.push(step.clone());
            }
        }
    }
    if steps.is_empty() {
        return Some(pivot_plan.clone());
    }
    let text = steps
        .iter()
        .map(Step::to_string)
        .collect::<Vec<_>>()
        .join(";");
    Some(parse_plan(&text, catalog).unwrap_or_else(|_| pivot_plan.clone()))
}

/// Runs the round with [`aggregate`] under `similarity` to choose the pivot, then synthesises
/// around it. `Ok(None)` when no answer is a valid plan.
pub fn synthesize(
    answers: &[Answer],
    reputations: &[Reputation],
    similarity: &dyn Similarity,
    catalog: &Catalog,
) -> Result<Option<Synthesis>, ConsensusError> {
    let outcome = aggregate(answers, reputations, similarity)?;
    let Some(pivot) = outcome.winner().map(|w| {
        outcome
            .providers
            .iter()
            .position(|p| *p == w.provider)
            .expect("the winner is a provider")
    }) else {
        return Ok(None);
    };
    Ok(synthesize_around(answers, reputations, pivot, catalog)
        .map(|plan| Synthesis { pivot, plan }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use skillchain_plan::Lcs;

    const GT: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";

    fn cat() -> Catalog {
        Catalog::skillchain_rtd()
    }

    fn answer(provider: &str, text: &str) -> Answer {
        Answer {
            provider: provider.into(),
            plan: parse_plan(text, &cat()).ok(),
        }
    }

    fn fresh(n: usize) -> Vec<Reputation> {
        vec![Reputation::default(); n]
    }

    fn run(answers: &[Answer], reps: &[Reputation]) -> Option<String> {
        synthesize(answers, reps, &Lcs, &cat())
            .unwrap()
            .map(|s| s.plan.to_text())
    }

    /// `GT` with the steps at `drop` left out.
    fn without(drop: &[usize]) -> String {
        GT.split(';')
            .enumerate()
            .filter(|(i, _)| !drop.contains(i))
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(";")
    }

    #[test]
    fn alignment_keeps_the_lcs_and_places_the_rest_in_gaps() {
        let p = |t: &str| parse_plan(t, &cat()).unwrap().steps().to_vec();
        let pivot = p("Atlas:Grasp;Vulcan:Cut;Iris:Measure");
        let plan = p("Iris:ScanQR;Atlas:Grasp;Iris:Measure;Vulcan:Paint");
        let a = align(&pivot, &plan);
        assert_eq!(a.kept, [true, false, true]);
        assert_eq!(a.inserted[0], p("Iris:ScanQR"));
        assert!(a.inserted[1].is_empty() && a.inserted[2].is_empty());
        assert_eq!(a.inserted[3], p("Vulcan:Paint"));
    }

    #[test]
    fn providers_erring_in_different_places_are_outvoted_everywhere() {
        // Every plan misses a different step; no provider's plan is right, the synthesis is.
        let answers = [
            answer("a", &without(&[4])),
            answer("b", &without(&[8])),
            answer("c", &without(&[0, 1])),
        ];
        assert_eq!(run(&answers, &fresh(3)).as_deref(), Some(GT));
    }

    #[test]
    fn insertions_need_a_majority_too() {
        let doubled = format!("{GT};Atlas:Grasp;Atlas:Navigate;Atlas:Deposit");
        let answers = [
            answer("a", GT),
            answer("b", &doubled),
            answer("c", GT),
            answer("d", &format!("Iris:Measure;{GT}")),
        ];
        assert_eq!(run(&answers, &fresh(4)).as_deref(), Some(GT));
    }

    #[test]
    fn reputation_weighs_the_votes() {
        // Around b's plan, two votes against one on step 4; the one counts for three.
        let answers = [
            answer("a", GT),
            answer("b", &without(&[4])),
            answer("c", &without(&[4])),
        ];
        let rep = |total| Reputation {
            total: Hundredths(total),
            rounds: 1,
        };
        let around_b =
            |reps: &[Reputation]| synthesize_around(&answers, reps, 1, &cat()).map(|p| p.to_text());
        assert_eq!(
            around_b(&[rep(300), rep(100), rep(100)]).as_deref(),
            Some(GT)
        );
        assert_eq!(
            around_b(&[rep(150), rep(100), rep(100)]),
            Some(without(&[4]))
        );
    }

    #[test]
    fn a_tie_keeps_the_pivots_choice() {
        let answers = [answer("a", GT), answer("b", &without(&[4]))];
        // The pivot is a (tie broken by name); one vote each on step 4: kept.
        assert_eq!(run(&answers, &fresh(2)).as_deref(), Some(GT));
    }

    #[test]
    fn invalid_answers_do_not_vote_and_none_valid_is_none() {
        let answers = [
            answer("a", &without(&[4])),
            answer("b", "Iris:Cut"),
            answer("c", "nonsense"),
        ];
        assert_eq!(run(&answers, &fresh(3)).as_deref(), Some(&*without(&[4])));
        assert_eq!(run(&answers[1..], &fresh(2)), None);
    }

    fn step() -> impl Strategy<Value = &'static str> {
        prop::sample::select(vec![
            "Atlas:Navigate",
            "Atlas:Grasp",
            "Atlas:Deposit",
            "Vulcan:Cut",
            "Iris:Photograph",
            "Iris:Measure",
        ])
    }

    fn plan_text() -> impl Strategy<Value = String> {
        prop::collection::vec(step(), 1..12).prop_map(|s| s.join(";"))
    }

    fn reputation() -> impl Strategy<Value = Reputation> {
        (0u64..1200, 0u64..4).prop_map(|(total, rounds)| Reputation {
            total: Hundredths(total * rounds),
            rounds,
        })
    }

    proptest! {
        #[test]
        fn identical_plans_synthesise_to_that_plan(
            text in plan_text(),
            reps in prop::collection::vec(reputation(), 1..7),
        ) {
            let answers: Vec<Answer> = (0..reps.len())
                .map(|i| answer(&format!("p{i}"), &text))
                .collect();
            prop_assert_eq!(run(&answers, &reps), Some(text));
        }

        #[test]
        fn provider_order_does_not_matter(
            texts in prop::collection::vec(prop_oneof![plan_text(), Just("Iris:Cut".to_string())], 1..7),
            reps in prop::collection::vec(reputation(), 7),
            rotation in 0usize..7,
            swap in (0usize..7, 0usize..7),
        ) {
            let mut round: Vec<(Answer, Reputation)> = texts
                .iter()
                .enumerate()
                .map(|(i, t)| (answer(&format!("p{i}"), t), reps[i]))
                .collect();
            let split = |r: &[(Answer, Reputation)]| -> (Vec<Answer>, Vec<Reputation>) {
                (r.iter().map(|x| x.0.clone()).collect(), r.iter().map(|x| x.1).collect())
            };
            let (a, r) = split(&round);
            let before = run(&a, &r);
            let n = round.len();
            round.rotate_left(rotation % n);
            round.swap(swap.0 % n, swap.1 % n);
            let (a, r) = split(&round);
            prop_assert_eq!(run(&a, &r), before);
        }

        #[test]
        fn three_agreeing_of_four_carry_their_plan(
            agreed in plan_text(),
            other in plan_text(),
            reps in prop::collection::vec(reputation(), 4),
            odd_one in 0usize..4,
        ) {
            let initial = Hundredths(400);
            let others: u128 = (0..4).filter(|&i| i != odd_one).map(|i| weight(&reps[i], initial)).sum();
            prop_assume!(others > weight(&reps[odd_one], initial));
            let answers: Vec<Answer> = (0..4)
                .map(|i| answer(&format!("p{i}"), if i == odd_one { &other } else { &agreed }))
                .collect();
            prop_assert_eq!(run(&answers, &reps), Some(agreed));
        }
    }
}
