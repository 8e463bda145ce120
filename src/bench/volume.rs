#![forbid(unsafe_code)]
//! The volume figures of `nullscope bench`: loading a 256³ float grid from a `.vol` file, the
//! exact profile of one ray through it, and the cost map of 256² rays, against their targets.

use std::sync::atomic::AtomicUsize;
use std::time::{Duration, Instant};

use nullscope_core::grid::{DVec3, DensityGrid, Ray};
use nullscope_core::volume::{Axis, VolumeMajorant, cost_map, load_vol, vol_bytes};
use serde::Serialize;

/// Voxels per axis of the bench's grid.
pub const VOLUME_RESOLUTION: usize = 256;

/// The volume figures, each the best of a few repetitions (wall-clock).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VolumeFigures {
    /// Voxels per axis.
    pub resolution: usize,
    /// Seconds to read the 256³ `.vol` file (64 MiB) into a checked grid.
    pub load_seconds: f64,
    /// Milliseconds for the exact profile of one corner-to-corner ray (clip, breaks, cubic
    /// pieces, the checked profile).
    pub ray_profile_milliseconds: f64,
    /// Cubic pieces of that ray.
    pub ray_pieces: usize,
    /// Seconds for the cost map of 256² rays along z under pbrt's 16³ majorant grid, on every
    /// core of the pool.
    pub cost_map_seconds: f64,
    /// Threads of the pool the cost map ran on.
    pub threads: usize,
}

/// A 256³ grid of smooth positive noise (the data does not change the timings much; it only
/// has to vary so that nothing is constant-folded).
fn bench_grid() -> DensityGrid {
    let n = VOLUME_RESOLUTION;
    let mut data = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let (fx, fy, fz) = (
                    x as f32 / n as f32,
                    y as f32 / n as f32,
                    z as f32 / n as f32,
                );
                data.push(1.0 + (fx * 9.0).sin() * (fy * 7.0).cos() * (fz * 5.0).sin());
            }
        }
    }
    DensityGrid::new([n; 3], 1, DVec3::splat(-1.0), DVec3::splat(1.0), data)
        .expect("the bench grid is valid")
}

fn best_of(repetitions: usize, mut work: impl FnMut()) -> Duration {
    (0..repetitions)
        .map(|_| {
            let start = Instant::now();
            work();
            start.elapsed()
        })
        .min()
        .unwrap_or_default()
}

/// Measures the volume figures; `None` when the temporary file cannot be written or read.
pub fn volume_figures() -> Option<VolumeFigures> {
    let grid = bench_grid();
    let path = std::env::temp_dir().join(format!("nullscope-bench-{}.vol", std::process::id()));
    std::fs::write(&path, vol_bytes(&grid)).ok()?;
    let mut loaded = None;
    let load = best_of(3, || loaded = load_vol(&path, u64::MAX).ok());
    let _ = std::fs::remove_file(&path);
    let loaded = loaded?;
    let ray = Ray {
        from: DVec3::new(-1.2, -1.1, -1.3),
        to: DVec3::new(1.3, 1.2, 1.1),
    };
    let mut pieces = 0;
    let profile = best_of(20, || {
        let profile = loaded
            .clip(&ray)
            .and_then(|clipped| loaded.ray_profile(&clipped, 0));
        pieces = profile.map_or(0, |profile| profile.pieces().len());
    });
    let done = AtomicUsize::new(0);
    let size = [VOLUME_RESOLUTION, VOLUME_RESOLUTION];
    let map = best_of(3, || {
        let _ = std::hint::black_box(cost_map(
            &loaded,
            Axis::Z,
            VolumeMajorant::Grid(16),
            size,
            &done,
            None,
        ));
    });
    Some(VolumeFigures {
        resolution: VOLUME_RESOLUTION,
        load_seconds: load.as_secs_f64(),
        ray_profile_milliseconds: profile.as_secs_f64() * 1e3,
        ray_pieces: pieces,
        cost_map_seconds: map.as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

/// The volume figures as text.
pub fn volume_text(figures: &VolumeFigures) -> String {
    format!(
        "\nvolume, a {n}³ float grid: load {load:.3} s; the exact profile of one ray \
         ({pieces} cubic pieces) {profile:.3} ms; cost map of {n}² rays on {threads} thread(s) \
         {map:.3} s\n",
        n = figures.resolution,
        load = figures.load_seconds,
        pieces = figures.ray_pieces,
        profile = figures.ray_profile_milliseconds,
        threads = figures.threads,
        map = figures.cost_map_seconds,
    )
}
