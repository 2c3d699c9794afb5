//! One consensus round for N providers and plans of L steps, and the two LCS algorithms side by
//! side, to choose the faster one for the peers (results in the crate README).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skillchain_plan::similarity::lcs::{lcs_length_bit_parallel, lcs_length_dp};
use skillchain_plan::{aggregate, parse_plan, Answer, Catalog, Lcs, Reputation};
use std::hint::black_box;
use std::time::Duration;

/// The paper's catalog's steps (`Robot:Skill`), in catalog order: what the plans are made of.
fn steps() -> Vec<String> {
    Catalog::skillchain_rtd()
        .steps()
        .iter()
        .map(ToString::to_string)
        .collect()
}

/// A fixed pseudo-random sequence (64-bit LCG), so every run measures the same plans.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// `n` plans of `len` step ids: one base plan, each copy with ~10% of its steps changed, like
/// providers that mostly agree.
fn plan_ids(n: usize, len: usize) -> Vec<Vec<u32>> {
    let mut rng = Lcg(len as u64 * 31 + n as u64);
    let alphabet = steps().len();
    let base: Vec<u32> = (0..len).map(|_| rng.next(alphabet) as u32).collect();
    (0..n)
        .map(|_| {
            base.iter()
                .map(|&s| {
                    if rng.next(10) == 0 {
                        rng.next(alphabet) as u32
                    } else {
                        s
                    }
                })
                .collect()
        })
        .collect()
}

fn answers(n: usize, len: usize) -> Vec<Answer> {
    let catalog = Catalog::skillchain_rtd();
    let steps = steps();
    plan_ids(n, len)
        .iter()
        .enumerate()
        .map(|(i, ids)| {
            let text: Vec<&str> = ids.iter().map(|&s| steps[s as usize].as_str()).collect();
            Answer {
                provider: format!("p{i:02}"),
                plan: parse_plan(&text.join(";"), &catalog).ok(),
            }
        })
        .collect()
}

fn lcs_algorithms(c: &mut Criterion) {
    let mut g = c.benchmark_group("lcs_pair");
    let alphabet = steps().len();
    for len in [12, 50, 200] {
        let p = plan_ids(2, len);
        g.bench_with_input(BenchmarkId::new("dp", len), &p, |b, p| {
            b.iter(|| lcs_length_dp(black_box(&p[0]), black_box(&p[1])))
        });
        g.bench_with_input(BenchmarkId::new("bit_parallel", len), &p, |b, p| {
            b.iter(|| lcs_length_bit_parallel(black_box(&p[0]), black_box(&p[1]), alphabet))
        });
    }
    g.finish();
}

fn rounds(c: &mut Criterion) {
    let mut g = c.benchmark_group("round");
    for n in [4, 8, 16, 32, 64] {
        for len in [12, 50, 200] {
            let a = answers(n, len);
            let reps = vec![Reputation::default(); n];
            g.bench_with_input(BenchmarkId::new(format!("n{n}"), len), &a, |b, a| {
                b.iter(|| aggregate(black_box(a), &reps, &Lcs).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(1)).sample_size(20);
    targets = lcs_algorithms, rounds
}
criterion_main!(benches);
