//! `sweeps`: the collusion, noise, synthesis, generic-mistakes, feedback and reputation-lag sweeps
//! over the benchmark's tasks, written as CSV and Markdown tables and FINDINGS.md into one
//! results folder (replaced as a whole).
//!
//! From the repository root:
//! `cargo run --release -p skillchain-benchmarks --bin sweeps -- --out benchmarks/results/sweeps`
//! (the tasks: `--tasks FILE`, else wherever `skillchain_rtd` finds SkillChain-RTD)

use anyhow::{bail, Context, Result};
use clap::Parser;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use skillchain_benchmarks::feasibility;
use skillchain_benchmarks::lag;
use skillchain_benchmarks::plots;
use skillchain_benchmarks::report::{self, Group, Series, Setup};
use skillchain_benchmarks::sweep::{
    collusion_grid, feedback_grid, generic_grid, lag_grid, noise_grid, synthesis_grid,
};
use skillchain_benchmarks::{run, Fleet, RunResult};
use skillchain_eval::{ground_truths, Method};
use skillchain_plan::{Catalog, Conditions, Lcs, Plan, Similarity, Step};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

const COMMAND: &str = "cargo run --release -p skillchain-benchmarks --bin sweeps -- --tasks ../shared/skillchain-rtd/tasks.csv --out benchmarks/results/sweeps";

#[derive(Parser)]
#[command(about = "Collusion, noise and synthesis sweeps over the SkillChain-RTD tasks")]
struct Args {
    /// The benchmark's tasks file (ID,Task,Decomposition) [default: SkillChain-RTD's, from
    /// $SKILLCHAIN_RTD_TASKS, $SKILLCHAIN_RTD or ../shared/skillchain-rtd].
    #[arg(long)]
    tasks: Option<PathBuf>,
    /// Results folder, replaced as a whole.
    #[arg(long, default_value = "benchmarks/results/sweeps")]
    out: PathBuf,
    /// Seeds per configuration (0, 1, …).
    #[arg(long, default_value_t = 100)]
    seeds: u64,
    /// Folder of the all-MiniLM-L6-v2 model (scripts/fetch-sbert-model.sh fills the default);
    /// without it the sweeps run without SBERT and say so.
    #[arg(long, value_name = "DIR", default_value_os_t = skillchain_sbert::default_model_dir())]
    sbert_model: PathBuf,
    /// Worker threads.
    #[arg(long, default_value_t = std::thread::available_parallelism().map_or(1, usize::from))]
    jobs: usize,
}

/// One sweep's grid and, once run, its groups.
struct Sweep {
    name: &'static str,
    fleets: Vec<Fleet>,
    /// Only LCS, the oracle's method (the lag sweeps: ten times the rounds, one method).
    lcs_only: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.seeds == 0 || args.jobs == 0 {
        bail!("--seeds and --jobs must be at least 1");
    }
    let catalog = Catalog::skillchain_rtd();
    let conditions = Conditions::skillchain_rtd();
    let tasks_file = match args.tasks {
        Some(path) => path,
        None => skillchain_rtd::tasks_file()?,
    };
    let tasks = skillchain_rtd::read_tasks(&tasks_file)?;
    let truths = ground_truths(&tasks.iter().collect::<Vec<_>>(), &catalog)
        .with_context(|| tasks_file.display().to_string())?;

    let mut notes = Vec::new();
    let (similarities, note) = Method::All.similarities(&args.sbert_model)?;
    if let Some(why) = note {
        eprintln!("note: sbert left out: {why}");
        notes.push(format!("SBERT was left out of this run: {why}"));
    }
    let methods: Vec<&dyn Similarity> = similarities.iter().map(AsRef::as_ref).collect();
    let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();

    let sweeps = [
        Sweep {
            name: "collusion",
            fleets: collusion_grid(),
            lcs_only: false,
        },
        Sweep {
            name: "noise",
            fleets: noise_grid(),
            lcs_only: false,
        },
        Sweep {
            name: "synthesis",
            fleets: synthesis_grid(),
            lcs_only: false,
        },
        Sweep {
            name: "generic",
            fleets: generic_grid(),
            lcs_only: false,
        },
        Sweep {
            name: "feedback",
            fleets: feedback_grid(),
            lcs_only: false,
        },
        Sweep {
            name: "lag_collusion",
            fleets: lag_grid(collusion_grid()),
            lcs_only: true,
        },
        Sweep {
            name: "lag_noise",
            fleets: lag_grid(noise_grid()),
            lcs_only: true,
        },
    ];
    let started = Instant::now();
    let groups = run_all(
        &sweeps,
        args.seeds,
        args.jobs,
        &truths,
        (&catalog, &conditions),
        &methods,
    );
    eprintln!(
        "{} runs in {:.1} s",
        groups.iter().flatten().map(|g| g.runs.len()).sum::<usize>(),
        started.elapsed().as_secs_f64()
    );

    let photo = Step::new("Iris", "Photograph");
    let mut setup = Setup {
        tasks: truths.len(),
        seeds: args.seeds as usize,
        methods: &names,
        photographed_tasks: truths.iter().filter(|t| t.steps().contains(&photo)).count(),
        notes,
        command: COMMAND,
    };
    write_results(&args.out, &sweeps, &groups, &mut setup)?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// Runs every (sweep, fleet, seed) on `jobs` threads, with a progress bar per sweep (a line per
/// tenth of it when stderr is not a terminal).
fn run_all(
    sweeps: &[Sweep],
    seeds: u64,
    jobs: usize,
    truths: &[Plan],
    (catalog, conditions): (&Catalog, &Conditions),
    methods: &[&dyn Similarity],
) -> Vec<Vec<Group>> {
    let work: Vec<(usize, usize, u64)> = sweeps
        .iter()
        .enumerate()
        .flat_map(|(s, sweep)| {
            (0..sweep.fleets.len()).flat_map(move |f| (0..seeds).map(move |seed| (s, f, seed)))
        })
        .collect();
    let progress = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} runs {elapsed}")
        .expect("a valid template")
        .progress_chars("=> ");
    let bars: Vec<ProgressBar> = sweeps
        .iter()
        .map(|s| {
            progress
                .add(ProgressBar::new(s.fleets.len() as u64 * seeds))
                .with_style(style.clone())
                .with_prefix(s.name)
        })
        .collect();
    // The bars draw only on a terminal; in a log, a line per tenth of each sweep instead.
    let log_progress = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<RunResult>>> = Mutex::new(vec![None; work.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(s, f, seed)) = work.get(i) else {
                    break;
                };
                let lcs: [&dyn Similarity; 1] = [&Lcs];
                let methods = if sweeps[s].lcs_only {
                    &lcs[..]
                } else {
                    methods
                };
                let r = run(
                    &sweeps[s].fleets[f],
                    seed,
                    truths,
                    catalog,
                    conditions,
                    methods,
                );
                done.lock().expect("no worker panics")[i] = Some(r);
                bars[s].inc(1);
                let (pos, len) = (bars[s].position(), bars[s].length().unwrap_or(0));
                if log_progress && (pos == len || pos % (len / 10).max(1) == 0) {
                    eprintln!(
                        "{}: {pos}/{len} runs ({:.0} s)",
                        sweeps[s].name,
                        started.elapsed().as_secs_f64()
                    );
                }
            });
        }
    });
    bars.iter().for_each(ProgressBar::finish);
    let done: Vec<RunResult> = done
        .into_inner()
        .expect("no worker panics")
        .into_iter()
        .map(|r| r.expect("every run finished"))
        .collect();
    sweeps
        .iter()
        .enumerate()
        .map(|(s, sweep)| {
            let (keys, runs): (Vec<(usize, u64)>, Vec<RunResult>) = work
                .iter()
                .zip(&done)
                .filter(|((ws, _, _), _)| *ws == s)
                .map(|(&(_, f, seed), r)| ((f, seed), r.clone()))
                .unzip();
            report::group(&sweep.fleets, &keys, runs)
        })
        .collect()
}

/// Draws the charts and writes every table and FINDINGS.md into a staging folder beside `out`,
/// then puts it in place of `out`.
fn write_results(
    out: &Path,
    sweeps: &[Sweep],
    groups: &[Vec<Group>],
    setup: &mut Setup,
) -> Result<()> {
    let name = out
        .file_name()
        .with_context(|| format!("{} is not a folder name", out.display()))?;
    let parent = out.parent().unwrap_or(Path::new(""));
    let staging = parent.join(format!(
        ".{}.staging-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("cannot create {}", staging.display()))?;
        let [collusion, noise, synthesis] = [&groups[0], &groups[1], &groups[2]];
        match plots::draw_all(&staging, setup.methods, collusion, noise, synthesis) {
            Ok(written) => eprintln!("drew {} charts (PNG and SVG)", written.len()),
            Err(e) => {
                eprintln!("note: no charts: {e}");
                setup
                    .notes
                    .push(format!("the charts could not be drawn: {e}"));
            }
        }
        for (file, text) in tables(sweeps, groups, setup) {
            let path = staging.join(file);
            std::fs::write(&path, text)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if out.is_dir() {
            std::fs::remove_dir_all(out)
                .with_context(|| format!("cannot replace {}", out.display()))?;
        }
        std::fs::rename(&staging, out)
            .with_context(|| format!("cannot move the results into {}", out.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&staging);
    }
    result
}

/// Every text file of the results: per sweep the raw runs, the summary and a Markdown table, and
/// FINDINGS.md.
fn tables(sweeps: &[Sweep], groups: &[Vec<Group>], setup: &Setup) -> Vec<(String, String)> {
    let methods = setup.methods;
    let mut all: Vec<Series> = (0..methods.len()).map(Series::Selected).collect();
    all.extend((0..methods.len()).map(Series::Captured));
    all.extend([
        Series::Synthesized,
        Series::Rebuilt,
        Series::Spoiled,
        Series::SomeRight,
    ]);
    let [collusion, noise, synthesis, generic, feedback, lag_collusion, lag_noise] = [
        &groups[0], &groups[1], &groups[2], &groups[3], &groups[4], &groups[5], &groups[6],
    ];
    let checked = feasibility::CheckedSweeps {
        collusion,
        noise,
        generic,
    };
    let mut files: Vec<(String, String)> = Vec::new();
    for (sweep, g) in sweeps.iter().zip(groups).filter(|(s, _)| !s.lcs_only) {
        files.push((
            format!("{}_runs.csv", sweep.name),
            report::runs_csv(g, methods),
        ));
        files.push((
            format!("{}_summary.csv", sweep.name),
            report::summary_csv(g, &all, methods),
        ));
    }
    files.push((
        "collusion.md".into(),
        format!(
            "# Collusion sweep\n\n![same attack](collusion_same_attack.png)\n\n![each its own](collusion_each_its_own.png)\n\n{}",
            report::collusion_markdown(collusion, methods)
        ),
    ));
    files.push((
        "noise.md".into(),
        format!(
            "# Noise sweep\n\n![noise](noise.png)\n\n{}",
            report::noise_markdown(noise, methods)
        ),
    ));
    files.push((
        "synthesis.md".into(),
        format!(
            "# Synthesis sweep\n\n![synthesis](synthesis.png)\n\n{}",
            report::synthesis_markdown(synthesis, methods)
        ),
    ));
    files.push((
        "feasibility.md".into(),
        feasibility::feasibility_markdown(checked, methods),
    ));
    files.push((
        "feedback.md".into(),
        feasibility::feedback_markdown(feedback, methods),
    ));
    files.push(("lag.md".into(), lag::lag_markdown(lag_collusion, lag_noise)));
    for (sweep, g) in sweeps.iter().zip(groups).filter(|(s, _)| s.lcs_only) {
        files.push((format!("{}_runs.csv", sweep.name), lag::lag_runs_csv(g)));
    }
    files.push((
        "feasibility_classes.csv".into(),
        feasibility::classes_csv(
            &[
                ("collusion", collusion),
                ("noise", noise),
                ("generic", generic),
            ],
            methods,
        ),
    ));
    files.push((
        "FINDINGS.md".into(),
        report::findings(setup, collusion, noise, synthesis)
            + "\n"
            + &feasibility::findings_section(checked, methods)
            + "\n"
            + &feasibility::feedback_findings(feedback, methods)
            + "\n"
            + &lag::lag_findings(lag_collusion, lag_noise),
    ));
    files
}
