//! `skillchain eval --plots DIR` through the real binary, on a small benchmark of its own: the
//! paper's figures land as PNG and SVG with their tables, the heatmap task is selectable and
//! falls back to the first task, and files without latencies leave out only the latency figure.

mod common;
use common::ok;

use std::fs;
use std::path::Path;
use std::process::Output;

const TASKS: &str = "ID,Task,Decomposition
3,Cut the bar.,Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut
5,Paint the chassis.,Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint
8,Scan the parcel.,Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR
";

fn eval(dir: &Path, outputs: &Path, heatmap_task: &str) -> Output {
    ok(&[
        "eval",
        "--tasks",
        dir.join("tasks.csv").to_str().unwrap(),
        "--outputs",
        outputs.to_str().unwrap(),
        "--method",
        "all",
        "--out",
        dir.join("eval").to_str().unwrap(),
        "--plots",
        dir.join("plots").to_str().unwrap(),
        "--heatmap-task",
        heatmap_task,
    ])
}

fn assert_figure(plots: &Path, stem: &str) {
    for ext in ["png", "svg"] {
        let path = plots.join(format!("{stem}.{ext}"));
        let len = fs::metadata(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .len();
        assert!(len > 1000, "{} has {len} bytes", path.display());
    }
}

fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn eval_plots_writes_the_papers_figures_and_tables() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("tasks.csv"), TASKS).unwrap();
    let outputs = d.path().join("outputs");
    ok(&[
        "simulate",
        "--tasks",
        d.path().join("tasks.csv").to_str().unwrap(),
        "--out",
        outputs.to_str().unwrap(),
        "--provider",
        "alpha=benign:error=0.1",
        "--provider",
        "beta=benign",
        "--provider",
        "gamma=adversarial",
    ]);
    eval(d.path(), &outputs, "5");
    let plots = d.path().join("plots");
    for stem in ["latency", "similarity", "task_5_pairwise", "reputation"] {
        assert_figure(&plots, stem);
    }
    assert_eq!(file_names(&plots).len(), 9, "{:?}", file_names(&plots));
    let readme = fs::read_to_string(plots.join("README.md")).unwrap();
    for expected in [
        "![Latency per provider](latency.png)",
        "| provider | answers | min ms |",
        "| provider | lcs | tfidf |",
        "## Task 5: pairwise similarity matrices",
        "(\"Paint the chassis.\")",
        "| lcs | alpha | beta | gamma | row sum |",
        "| lcs | gamma |",
        "after task 8",
    ] {
        assert!(readme.contains(expected), "no {expected:?} in\n{readme}");
    }

    // A task that is not evaluated: the first task's matrices, with a note.
    let out = eval(d.path(), &outputs, "99");
    let note = String::from_utf8_lossy(&out.stderr);
    assert!(
        note.contains("task 99 is not among the evaluated tasks; the matrices shown are task 3's"),
        "{note}"
    );
    assert_figure(&plots, "task_3_pairwise");
    assert!(
        !file_names(&plots).iter().any(|n| n.starts_with(".staging")),
        "no staging folder left behind"
    );
}

#[test]
fn outputs_without_latency_leave_out_only_the_latency_figure() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("tasks.csv"), TASKS).unwrap();
    let outputs = d.path().join("outputs");
    fs::create_dir(&outputs).unwrap();
    let answers: String = TASKS.lines().skip(1).map(|l| format!("{l}\n")).collect();
    for model in ["a", "b"] {
        fs::write(
            outputs.join(format!("llm_{model}.csv")),
            format!("ID,Task,Decomposition\n{answers}"),
        )
        .unwrap();
    }
    eval(d.path(), &outputs, "17");
    let plots = d.path().join("plots");
    assert_eq!(
        file_names(&plots),
        [
            "README.md",
            "reputation.png",
            "reputation.svg",
            "similarity.png",
            "similarity.svg",
            "task_3_pairwise.png",
            "task_3_pairwise.svg"
        ]
    );
    let readme = fs::read_to_string(plots.join("README.md")).unwrap();
    assert!(readme.contains("No provider file has Latency values: no latency figure."));
}
