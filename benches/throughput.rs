//! `cargo bench`: throughput of the tracker core in tentative collisions per second on one core,
//! beside the bare loop that bounds it, and the parallel scaling of 10⁶ walks on 1 and 2 threads.
//!
//! The scenarios are those of `nullscope bench` ([`nullscope::bench::scenarios`]). Criterion
//! prints each throughput as `elem/s`, an element being a tentative collision (a step of the
//! bare loop). After the run, a table gives each figure as a ratio to the bare loop.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use nullscope::bench::{
    LONG_PROFILE_SCENARIO, REFERENCE_SCENARIO, SCALING_WALKS, bare_loop, bare_loop_std_ln,
    scenarios, time_parallel,
};

/// Walks per measured iteration of a scenario.
const WALKS_PER_ITERATION: u64 = 4096;

/// Steps per measured iteration of the bare loop.
const BARE_STEPS: u64 = 1 << 16;

const GROUP: &str = "one-core";

fn output_directory() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(
            || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"),
            PathBuf::from,
        )
        .join("criterion")
}

fn one_core(c: &mut Criterion, tentative: &mut Vec<(String, u64)>) {
    let mut group = c.benchmark_group(GROUP);
    group.throughput(Throughput::Elements(BARE_STEPS));
    group.bench_function("limit/bare-loop", |b| {
        b.iter(|| black_box(bare_loop(black_box(BARE_STEPS))));
    });
    group.bench_function("limit/bare-loop-std-ln", |b| {
        b.iter(|| black_box(bare_loop_std_ln(black_box(BARE_STEPS))));
    });
    tentative.push(("limit/bare-loop".to_owned(), BARE_STEPS));
    tentative.push(("limit/bare-loop-std-ln".to_owned(), BARE_STEPS));
    for scenario in scenarios() {
        // The same walks every iteration, so the count of tentative collisions is fixed.
        let count = scenario.run_walks(0, WALKS_PER_ITERATION).tentative;
        group.throughput(Throughput::Elements(count));
        group.bench_function(scenario.name, |b| {
            b.iter(|| black_box(scenario.run_walks(0, WALKS_PER_ITERATION)));
        });
        tentative.push((scenario.name.to_owned(), count));
    }
    group.finish();
}

fn scaling(c: &mut Criterion) {
    let all = scenarios();
    let Some(reference) = all.iter().find(|s| s.name == REFERENCE_SCENARIO) else {
        return;
    };
    let mut group = c.benchmark_group("scaling");
    group.sample_size(10);
    group.throughput(Throughput::Elements(SCALING_WALKS));
    for threads in [1, 2] {
        group.bench_with_input(
            BenchmarkId::new("ratio-8-point-1e6-walks-threads", threads),
            &threads,
            |b, &threads| {
                b.iter_custom(|iterations| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iterations {
                        let (seconds, accumulator) =
                            time_parallel(reference, threads, SCALING_WALKS, 1)
                                .expect("thread pool");
                        black_box(accumulator);
                        total += Duration::from_secs_f64(seconds);
                    }
                    total
                });
            },
        );
    }
    group.finish();
}

/// The mean time per iteration that criterion saved for a benchmark, in nanoseconds. `folders`
/// are the group, the function id and, for a parametrised benchmark, the parameter.
fn saved_mean_ns(folders: &[&str]) -> Option<f64> {
    let mut path = output_directory();
    for folder in folders {
        // Criterion names a folder after its part of the id, with `/` made safe.
        path.push(folder.replace('/', "_"));
    }
    let path = path.join("new").join("estimates.json");
    let text = std::fs::read_to_string(path).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["mean"]["point_estimate"].as_f64()
}

fn ratio_table(tentative: &[(String, u64)]) {
    let rate = |id: &str, count: u64| saved_mean_ns(&[GROUP, id]).map(|ns| count as f64 / ns * 1e3);
    let Some(limit) = rate("limit/bare-loop", BARE_STEPS) else {
        return;
    };
    println!("\nthroughput on one core, as a ratio to the bare loop (criterion means):");
    println!("{:<42} {:>10} {:>8}", "benchmark", "M elem/s", "× limit");
    let mut figures = Vec::new();
    for (name, count) in tentative {
        if let Some(r) = rate(name, *count) {
            println!("{name:<42} {r:>10.1} {:>8.2}", r / limit);
            figures.push((name.clone(), r));
        }
    }
    let find = |name: &str| figures.iter().find(|(n, _)| n == name).map(|(_, r)| *r);
    if let (Some(reference), Some(long)) = (find(REFERENCE_SCENARIO), find(LONG_PROFILE_SCENARIO)) {
        println!(
            "time per collision, {LONG_PROFILE_SCENARIO} over {REFERENCE_SCENARIO}: {:.3} \
             (target ≤ 1.3)",
            reference / long
        );
    }
    let threads =
        |n: u32| saved_mean_ns(&["scaling", "ratio-8-point-1e6-walks-threads", &n.to_string()]);
    if let (Some(one), Some(two)) = (threads(1), threads(2)) {
        println!(
            "10^6 walks: 1 thread {:.3} s, 2 threads {:.3} s, speed-up {:.2}× (target ≥ 1.8)",
            one / 1e9,
            two / 1e9,
            one / two
        );
    }
}

fn main() {
    let mut criterion = Criterion::default()
        .output_directory(&output_directory())
        .configure_from_args();
    let mut tentative = Vec::new();
    one_core(&mut criterion, &mut tentative);
    scaling(&mut criterion);
    criterion.final_summary();
    ratio_table(&tentative);
}
