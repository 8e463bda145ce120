//! Delta tracking on nullscope's `step.json` scene, in one file of Rust with no crate.
//!
//! ```sh
//! rustc -O -o delta_tracker docs/examples/delta_tracker.rs
//! ./delta_tracker 100000 1 samples.csv        # walks, seed, output
//! nullscope check assets/scenes/step.json samples.csv
//! ```
//!
//! It writes one row per walk, `distance,weight,event`, the form `nullscope check` reads.

use std::fs::File;
use std::io::{BufWriter, Write};

/// step.json: μt is piecewise linear through these (t, μ) points, plus a homogeneous 0.1; the
/// albedo is 0.8 everywhere; the majorant is the constant 3.5; the ray has length 4.
const POINTS: [(f64, f64); 6] = [(0.0, 0.5), (1.0, 0.5), (1.0, 3.0), (2.5, 3.0), (2.5, 0.2), (4.0, 0.2)];
const FOG: f64 = 0.1;
const ALBEDO: f64 = 0.8;
const SIGMA_MAJ: f64 = 3.5;
const LENGTH: f64 = 4.0;

/// μt(t): the piecewise-linear part (right-continuous at a jump) plus the fog.
fn sigma_t(t: f64) -> f64 {
    for pair in POINTS.windows(2) {
        let ((t0, mu0), (t1, mu1)) = (pair[0], pair[1]);
        if t0 <= t && t < t1 {
            return mu0 + (mu1 - mu0) * (t - t0) / (t1 - t0) + FOG;
        }
    }
    POINTS[POINTS.len() - 1].1 + FOG
}

/// SplitMix64: a small generator of 64-bit words, enough for an example.
struct SplitMix64(u64);

impl SplitMix64 {
    /// A uniform sample `u` in [0, 1).
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(walks), Some(seed), Some(path)) = (
        args.get(1).and_then(|a| a.parse::<u64>().ok()),
        args.get(2).and_then(|a| a.parse::<u64>().ok()),
        args.get(3),
    ) else {
        eprintln!("usage: delta_tracker WALKS SEED OUT.csv");
        std::process::exit(2);
    };
    let mut rng = SplitMix64(seed);
    let mut out = BufWriter::new(File::create(path)?);
    writeln!(out, "distance,weight,event")?;
    for _ in 0..walks {
        let mut t = 0.0;
        loop {
            t -= (1.0 - rng.uniform()).ln() / SIGMA_MAJ;
            if t >= LENGTH {
                writeln!(out, "{LENGTH},1,escape")?;
                break;
            }
            if rng.uniform() * SIGMA_MAJ < sigma_t(t) {
                let event = if rng.uniform() < ALBEDO { "scattering" } else { "absorption" };
                writeln!(out, "{t},1,{event}")?;
                break;
            }
        }
    }
    out.flush()
}
