//! Checks against the real all-MiniLM-L6-v2 in `default_model_dir()`. Without the model these
//! tests fail and say how to fetch it (`scripts/fetch-sbert-model.sh`), unless
//! `SKILLCHAIN_SKIP_SBERT=1` is set, in which case they pass without checking anything.

use skillchain_plan::{Hundredths, Similarity, Step};
use skillchain_sbert::{default_model_dir, SbertError, SbertSimilarity};
use std::sync::OnceLock;

fn model() -> Option<&'static SbertSimilarity> {
    static MODEL: OnceLock<Option<SbertSimilarity>> = OnceLock::new();
    MODEL
        .get_or_init(|| match SbertSimilarity::load(&default_model_dir()) {
            Ok(model) => Some(model),
            Err(e @ SbertError::MissingFiles { .. })
                if std::env::var("SKILLCHAIN_SKIP_SBERT").as_deref() == Ok("1") =>
            {
                eprintln!("SKILLCHAIN_SKIP_SBERT=1, not checking SBERT: {e}");
                None
            }
            Err(e) => panic!("{e}\n(set SKILLCHAIN_SKIP_SBERT=1 to skip the SBERT tests)"),
        })
        .as_ref()
}

fn plan(text: &str) -> Vec<Step> {
    text.split(';')
        .map(|s| {
            let (robot, skill) = s.split_once(':').expect("Robot:Skill");
            Step::new(robot, skill)
        })
        .collect()
}

fn embed_one(m: &SbertSimilarity, text: &str) -> Vec<f32> {
    m.embed(&[text]).unwrap().remove(0)
}

fn cosine(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>()
}

/// Task 1 of SkillChain-RTD, its ground truth.
const TASK_1: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;\
                      Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

#[test]
fn hello_world_matches_the_published_reference() {
    let Some(m) = model() else { return };
    // The first five values of sentence-transformers' all-MiniLM-L6-v2 embedding of
    // "hello world" (mean pooling, normalised), as fastembed's test suite pins them
    // (CANONICAL_VECTOR_VALUES, compared there with atol 1e-3; this port agrees to about 1e-6).
    let reference = [-0.034478f32, 0.03102, 0.00673, 0.02611, -0.039362];
    let e = embed_one(m, "hello world");
    assert_eq!(e.len(), 384);
    for (i, (got, want)) in e.iter().zip(reference).enumerate() {
        assert!(
            (got - want).abs() < 1e-4,
            "value {i}: got {got}, want {want}"
        );
    }
}

#[test]
fn embeddings_are_unit_vectors_and_ignore_case_and_spacing() {
    let Some(m) = model() else { return };
    let base = embed_one(m, "Atlas:Navigate");
    let norm = base.iter().map(|x| x * x).sum::<f32>().sqrt();
    assert!((norm - 1.0).abs() < 1e-5, "norm {norm}");
    // The tokenizer lowercases and splits at punctuation and white space.
    for variant in ["Atlas:Navigate ", "  atlas : navigate", "ATLAS:NAVIGATE"] {
        let c = cosine(&base, &embed_one(m, variant));
        assert!(c > 0.99999, "{variant:?}: cosine {c}");
    }
    let other = cosine(&base, &embed_one(m, "Vulcan:Paint"));
    assert!(
        other < 0.9,
        "Atlas:Navigate vs Vulcan:Paint: cosine {other}"
    );
}

#[test]
fn padding_in_a_batch_does_not_change_an_embedding() {
    let Some(m) = model() else { return };
    let alone = embed_one(m, "Iris:ScanQR");
    let batch = m
        .embed(&[
            "Iris:ScanQR",
            "Atlas:Navigate to the depot, grasp the metal and bring it to Vulcan",
        ])
        .unwrap();
    for (a, b) in alone.iter().zip(&batch[0]) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
}

#[test]
fn plan_similarity_is_order_agnostic() {
    let Some(m) = model() else { return };
    assert_eq!(m.name(), "sbert");
    let truth = plan(TASK_1);
    let same = m.similarity(&truth, &truth);
    assert!((same - 1.0).abs() < 1e-9, "identical: {same}");

    let mut reversed = truth.clone();
    reversed.reverse();
    let reordered = m.similarity(&truth, &reversed);
    assert!(reordered > 0.999, "reversed: {reordered}");

    let different = m.similarity(&truth, &plan("Iris:Photograph;Vulcan:Paint;Vulcan:Join"));
    assert!(
        different < reordered - 0.1,
        "different: {different}, reversed: {reordered}"
    );
    assert!((0.0..=1.0).contains(&different));
    assert_eq!(
        different,
        m.similarity(&plan("Iris:Photograph;Vulcan:Paint;Vulcan:Join"), &truth)
    );
}

#[test]
fn empty_plans() {
    let Some(m) = model() else { return };
    let truth = plan(TASK_1);
    assert_eq!(m.similarity(&[], &[]), 1.0);
    assert_eq!(m.similarity(&truth, &[]), 0.0);
    assert_eq!(m.similarity(&[], &truth), 0.0);
}

#[test]
fn the_round_matrix_cannot_tell_a_reordered_plan_from_the_truth() {
    let Some(m) = model() else { return };
    let truth = plan(TASK_1);
    let mut reversed = truth.clone();
    reversed.reverse();
    let shorter = plan("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut");
    let plans: [&[Step]; 4] = [&truth, &truth, &shorter, &reversed];
    let matrix = m.matrix(&plans);
    for (i, row) in matrix.iter().enumerate() {
        assert_eq!(row[i], Hundredths::ONE);
        for (j, v) in row.iter().enumerate() {
            assert_eq!(*v, matrix[j][i]);
        }
    }
    // The paper's point: the adversary's reordering scores like an exact copy.
    assert_eq!(matrix[0][3], Hundredths::ONE);
    assert!(matrix[0][2] < Hundredths::ONE);
}
