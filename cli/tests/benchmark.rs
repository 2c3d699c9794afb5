//! The issue's acceptance run, through the real binary: simulate three benign providers and one
//! adversary over SkillChain-RTD, evaluate with every method, and check what a reader of the
//! paper expects — by LCS the adversary ends with the lowest reputation and the selected plan is
//! the ground truth wherever three providers gave it; bad inputs fail with a clear message and
//! write nothing.

mod common;
use common::{ok, skillchain, tasks_file};

use std::path::Path;

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `skillchain simulate`'s arguments: the tasks of `tasks` answered into `out`, then `options`.
fn simulate<'a>(tasks: &'a Path, out: &'a Path, options: &[&'a str]) -> Vec<&'a str> {
    [
        &["simulate", "--tasks", path(tasks), "--out", path(out)][..],
        options,
    ]
    .concat()
}

/// `skillchain eval`'s arguments: the answers in `outputs` to the tasks of `tasks`, `options`,
/// the results into `out`.
fn eval<'a>(
    tasks: &'a Path,
    outputs: &'a Path,
    options: &[&'a str],
    out: &'a Path,
) -> Vec<&'a str> {
    [
        &["eval", "--tasks", path(tasks), "--outputs", path(outputs)][..],
        options,
        &["--out", path(out)],
    ]
    .concat()
}

fn last_row(csv_path: &Path) -> (Vec<String>, Vec<String>) {
    let text = std::fs::read_to_string(csv_path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let split = |l: &str| l.split(',').map(String::from).collect::<Vec<_>>();
    (split(lines[0]), split(lines[lines.len() - 1]))
}

#[test]
fn adversary_is_outvoted_and_loses_reputation_under_lcs() {
    let dir = tempfile::tempdir().unwrap();
    let (outputs, results) = (dir.path().join("outputs"), dir.path().join("eval"));
    let tasks = tasks_file();
    ok(&simulate(
        &tasks,
        &outputs,
        &[
            "--seed",
            "11",
            "--provider",
            "gpt=benign:error=0.1",
            "--provider",
            "gemini=benign:error=0.1",
            "--provider",
            "mistral=benign:error=0.1",
            "--provider",
            "claude=adversarial",
        ],
    ));
    let header = std::fs::read_to_string(outputs.join("llm_claude.csv")).unwrap();
    assert!(
        header.lines().next().unwrap().contains("Simulated"),
        "files say they are simulated"
    );

    let printed = ok(&eval(&tasks, &outputs, &["--method", "all"], &results)).stdout;
    let printed = String::from_utf8(printed).unwrap();
    assert!(printed.contains("lowest final reputation"), "{printed}");

    let (names, last) = last_row(&results.join("pairwise_lcs/reputations.csv"));
    let reps: Vec<f64> = last[1..].iter().map(|v| v.parse().unwrap()).collect();
    let lowest = (0..reps.len())
        .min_by(|&a, &b| reps[a].total_cmp(&reps[b]))
        .unwrap();
    assert_eq!(
        names[lowest + 1],
        "claude",
        "LCS reputations at the end: {names:?} {reps:?}"
    );

    // Wherever at least three providers answered the ground truth, LCS selected it.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("summary.json")).unwrap())
            .unwrap();
    let lcs = summary
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == "lcs")
        .unwrap();
    let mut agreeing = 0;
    for round in lcs["rounds"].as_array().unwrap() {
        let right = round["providerCorrect"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c.as_bool().unwrap())
            .count();
        if right >= 3 {
            agreeing += 1;
            assert!(
                round["winnerCorrect"].as_bool().unwrap(),
                "task {} chose wrongly",
                round["taskId"]
            );
        }
    }
    assert!(
        agreeing >= 20,
        "only {agreeing} tasks with three correct providers"
    );

    for method in ["lcs", "tfidf", "exact"] {
        assert!(results.join(format!("similarity_{method}.csv")).is_file());
        assert!(results
            .join(format!("pairwise_{method}/task_17_pairwise_similarity.tsv"))
            .is_file());
        assert!(results
            .join(format!(
                "pairwise_{method}/selected_model_similarity_to_ground_truth.csv"
            ))
            .is_file());
    }
    let matrix =
        std::fs::read_to_string(results.join("pairwise_lcs/task_17_pairwise_similarity.tsv"))
            .unwrap();
    assert_eq!(
        matrix.lines().next().unwrap(),
        "claude\tgemini\tgpt\tmistral\tsum"
    );
}

#[test]
fn same_seed_gives_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let tasks = tasks_file();
    let run = |name: &str| {
        let out = dir.path().join(name);
        ok(&simulate(
            &tasks,
            &out,
            &["--seed", "5", "--provider", "a=benign:error=0.3"],
        ));
        std::fs::read_to_string(out.join("llm_a.csv")).unwrap()
    };
    assert_eq!(run("one"), run("two"));
}

#[test]
fn bad_outputs_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let outputs = dir.path().join("outputs");
    std::fs::create_dir(&outputs).unwrap();
    std::fs::write(
        outputs.join("llm_a.csv"),
        "ID,Task,Decomposition,Latency\n1,x,Atlas:Grasp,10\n",
    )
    .unwrap();
    std::fs::write(
        outputs.join("llm_b.csv"),
        "ID,Task,Decomposition,Latency\n1,x,Atlas:Grasp,10\n99,y,Atlas:Grasp,10\n",
    )
    .unwrap();
    let results = dir.path().join("eval");
    let out = skillchain(&eval(&tasks_file(), &outputs, &[], &results));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("llm_b.csv: line 3: task ID \"99\" is not in the tasks file"),
        "{err}"
    );
    assert!(
        !results.exists(),
        "nothing is written when the input is bad"
    );

    let bad = skillchain(&simulate(
        &tasks_file(),
        Path::new("x"),
        &["--provider", "a=benign:error=3"],
    ));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("between 0 and 1"));
}

#[test]
fn check_plan_prints_feasible_or_the_violated_condition_with_its_step() {
    let ok = skillchain(&[
        "check-plan",
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint",
    ]);
    assert!(ok.status.success());
    assert_eq!(
        String::from_utf8_lossy(&ok.stdout),
        "feasible: 5 steps, every declared condition holds\n"
    );
    let bad = skillchain(&[
        "check-plan",
        "--catalog",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../crates/plan/catalog/skillchain-rtd.json"
        ),
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Vulcan:Paint;Atlas:Deposit",
    ]);
    assert!(!bad.status.success());
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr),
        "error: infeasible: step 4 Vulcan:Paint requires objectHere: the object is held by Atlas; Atlas must Deposit it first\n"
    );
    let dir = tempfile::tempdir().unwrap();
    let bare = dir.path().join("bare.json");
    std::fs::write(
        &bare,
        r#"{"robotTypes":[{"name":"Atlas","skills":[{"name":"Deposit"}]}]}"#,
    )
    .unwrap();
    let unconstrained = skillchain(&[
        "check-plan",
        "--catalog",
        bare.to_str().unwrap(),
        "Atlas:Deposit",
    ]);
    assert!(
        unconstrained.status.success(),
        "a catalog without conditions allows every plan"
    );
}
