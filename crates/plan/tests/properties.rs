//! Property tests of the plan domain: similarity laws, LCS bounds, selection invariance under
//! permutation of providers, reputation bounds, and parser round trips.

use proptest::prelude::*;
use skillchain_plan::similarity::lcs::{lcs_length, lcs_length_bit_parallel, lcs_length_dp};
use skillchain_plan::{
    aggregate, parse_plan, Answer, Catalog, Exact, Hundredths, Lcs, Plan, Reputation, Similarity,
    Step, TfIdf,
};

fn catalog() -> Catalog {
    Catalog::skillchain_rtd()
}

/// Any step of the paper's catalog.
fn step() -> impl Strategy<Value = Step> {
    prop::sample::select(catalog().steps())
}

fn steps(max: usize) -> impl Strategy<Value = Vec<Step>> {
    prop::collection::vec(step(), 0..max)
}

fn plan_of(steps: &[Step]) -> Option<Plan> {
    let text: Vec<String> = steps.iter().map(Step::to_string).collect();
    parse_plan(&text.join(";"), &catalog()).ok()
}

fn measures() -> Vec<Box<dyn Similarity>> {
    vec![Box::new(Lcs), Box::new(TfIdf), Box::new(Exact)]
}

proptest! {
    #[test]
    fn similarity_is_symmetric_bounded_and_one_on_equal_plans(a in steps(30), b in steps(30)) {
        for m in measures() {
            let ab = m.similarity(&a, &b);
            let ba = m.similarity(&b, &a);
            prop_assert!((ab - ba).abs() < 1e-12, "{} not symmetric", m.name());
            prop_assert!((0.0..=1.0).contains(&ab), "{} out of range: {ab}", m.name());
            prop_assert!((m.similarity(&a, &a) - 1.0).abs() < 1e-12, "{} not 1 on equal plans", m.name());
            let mat = m.matrix(&[&a, &b]);
            prop_assert_eq!(mat[0][1], mat[1][0]);
            prop_assert!(mat[0][1] <= Hundredths::ONE);
        }
    }

    #[test]
    fn lcs_is_never_longer_than_the_shorter_plan(a in steps(80), b in steps(80)) {
        let l = lcs_length(&a, &b);
        prop_assert!(l <= a.len().min(b.len()));
        prop_assert_eq!(l, lcs_length_dp(&a, &b));
    }

    #[test]
    fn bit_parallel_lcs_equals_the_dp(a in prop::collection::vec(0u32..6, 0..300), b in prop::collection::vec(0u32..6, 0..300)) {
        prop_assert_eq!(lcs_length_bit_parallel(&a, &b, 6), lcs_length_dp(&a, &b));
    }

    #[test]
    fn selection_does_not_depend_on_provider_order(
        plans in prop::collection::vec(prop::option::of(steps(12)), 2..7),
        history in prop::collection::vec((0u64..2000, 0u64..5), 7),
        shuffle in any::<prop::sample::Index>(),
        rotate in 0usize..7,
    ) {
        let n = plans.len();
        let answers: Vec<Answer> = plans
            .iter()
            .enumerate()
            .map(|(i, p)| Answer { provider: format!("p{i}"), plan: p.as_deref().and_then(plan_of) })
            .collect();
        let reps: Vec<Reputation> = history[..n]
            .iter()
            .map(|&(total, rounds)| Reputation { total: Hundredths(total.min(100 * n as u64 * rounds)), rounds })
            .collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.rotate_left(rotate % n);
        let k = shuffle.index(n);
        order.swap(0, k);
        let permuted: Vec<Answer> = order.iter().map(|&i| answers[i].clone()).collect();
        let permuted_reps: Vec<Reputation> = order.iter().map(|&i| reps[i]).collect();
        for m in measures() {
            let a = aggregate(&answers, &reps, m.as_ref()).unwrap();
            let b = aggregate(&permuted, &permuted_reps, m.as_ref()).unwrap();
            prop_assert_eq!(a.winner().map(|w| &w.provider), b.winner().map(|w| &w.provider));
        }
    }

    #[test]
    fn reputation_stays_within_zero_and_n(rounds in prop::collection::vec(prop::collection::vec(prop::option::of(steps(10)), 4), 1..20)) {
        let n = 4u64;
        let mut reps = vec![Reputation::default(); 4];
        for plans in rounds {
            let answers: Vec<Answer> = plans
                .iter()
                .enumerate()
                .map(|(i, p)| Answer { provider: format!("p{i}"), plan: p.as_deref().and_then(plan_of) })
                .collect();
            let out = aggregate(&answers, &reps, &Lcs).unwrap();
            for (r, s) in reps.iter_mut().zip(&out.scores) {
                *r = s.reputation_after;
                let v = r.value(out.initial_reputation).as_f64();
                prop_assert!((0.0..=n as f64).contains(&v), "reputation {v}");
            }
        }
    }

    #[test]
    fn canonical_text_parses_back_to_the_same_plan(s in steps(40)) {
        if let Some(p) = plan_of(&s) {
            prop_assert_eq!(p.steps(), &s[..]);
            prop_assert_eq!(parse_plan(&p.to_text(), &catalog()).unwrap(), p);
        } else {
            prop_assert!(s.is_empty());
        }
    }

    #[test]
    fn parser_never_panics(text in ".{0,400}") {
        let _ = parse_plan(&text, &catalog());
    }
}
