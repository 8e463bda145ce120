//! The hot loop allocates nothing: a counting global allocator sees zero allocations while walks
//! of every method run with traces off, on every preset scene.
//!
//! The counter is per thread, so that whatever the test harness does on other threads is not
//! counted. A positive control (a walk that records its trace into a `Vec`) shows that the
//! counter does count.

// The only unsafe code outside `src/numerics/unchecked.rs`: a `GlobalAlloc` implementation must be an
// `unsafe impl`.
// It forwards every call to the system allocator unchanged and only bumps a counter.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::sync::Arc;

use nullscope_core::stats::{Accumulator, run_range, run_range_rgb};
use nullscope_core::{
    CHROMATIC_PRESETS, Event, Family, Method, NoTrace, PRESETS, Preset, RunOptions, walk_rng,
};

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: a thread that is being torn down has no counter any more.
    let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
}

// SAFETY: every method forwards to `System` with the same arguments, which upholds the
// `GlobalAlloc` contract; counting touches only a const-initialised thread-local `Cell`, which
// never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract for `alloc` is passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Allocations made by this thread while `work` runs.
fn allocations_in(work: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    work();
    ALLOCATIONS.with(Cell::get) - before
}

const WALKS: u64 = 2_000;

/// Asserts that every method of `expected` was counted on at least one preset of `presets`.
fn assert_every_method_ran(
    counted: &BTreeMap<&str, usize>,
    expected: impl Iterator<Item = Method>,
    presets: &[Preset],
) {
    for method in expected {
        assert!(
            counted.get(method.name()).copied().unwrap_or(0) >= 1,
            "{method} ran on none of {:?}: its check() refused every one",
            presets.iter().map(|preset| preset.id).collect::<Vec<_>>()
        );
    }
}

#[test]
fn walks_of_every_method_allocate_nothing_with_traces_off() {
    let options = RunOptions {
        allow_bias: true,
        ..RunOptions::default()
    };
    // How many presets each method ran on: a method refused everywhere would otherwise go unseen.
    let mut checked: BTreeMap<&str, usize> = BTreeMap::new();
    for preset in PRESETS {
        let scene = preset.scene().unwrap();
        let setup = Arc::new(scene.setup(&options).unwrap());
        for &method in Method::ALL {
            let prepared = method.prepare(&setup).unwrap();
            if prepared.check().is_err() {
                // Refused up front (too costly for the cap): no walk would run.
                continue;
            }
            // One walk outside the count, so that nothing lazy is counted.
            black_box(prepared.walk(&mut walk_rng(1, 0), &mut NoTrace));
            let direct = allocations_in(|| {
                for walk_index in 0..WALKS {
                    let mut rng = walk_rng(1, walk_index);
                    black_box(prepared.walk(&mut rng, &mut NoTrace));
                }
            });
            assert_eq!(
                direct, 0,
                "{method} on {}: {direct} allocation(s) in {WALKS} walks",
                preset.id
            );
            // The loop of each parallel chunk, accumulator included.
            let mut accumulator =
                Accumulator::new(setup.media().grey().expect("a grey setup").length(), 64);
            let in_range = allocations_in(|| {
                run_range(&prepared, 1, 0, WALKS, &mut accumulator, |_, result| {
                    black_box(result);
                });
            });
            assert_eq!(
                in_range, 0,
                "{method} on {}: {in_range} allocation(s) in run_range of {WALKS} walks",
                preset.id
            );
            assert_eq!(accumulator.walks(), WALKS);
            *checked.entry(method.name()).or_default() += 1;
        }
    }
    // With --allow-bias every method runs somewhere: the light methods on point-light, analytic
    // on homogeneous, the others on most presets.
    assert_every_method_ran(&checked, Method::ALL.iter().copied(), PRESETS);
}

#[test]
fn chromatic_walks_allocate_nothing_with_traces_off() {
    let mut checked: BTreeMap<&str, usize> = BTreeMap::new();
    for preset in CHROMATIC_PRESETS {
        let scene = preset.scene().unwrap();
        let setup = Arc::new(scene.setup(&RunOptions::default()).unwrap());
        for &method in Method::ALL {
            let prepared = method.prepare(&setup).unwrap();
            if prepared.check().is_err() {
                continue;
            }
            black_box(prepared.walk_rgb(&mut walk_rng(1, 0), &mut NoTrace));
            let direct = allocations_in(|| {
                for walk_index in 0..WALKS {
                    let mut rng = walk_rng(1, walk_index);
                    black_box(prepared.walk_rgb(&mut rng, &mut NoTrace));
                }
            });
            assert_eq!(
                direct, 0,
                "{method} on {}: {direct} allocation(s)",
                preset.id
            );
            let mut accumulator = Accumulator::for_setup(&setup, 64);
            let in_range = allocations_in(|| {
                run_range_rgb(&prepared, 1, 0, WALKS, &mut accumulator, |_, sample| {
                    black_box(sample);
                });
            });
            assert_eq!(
                in_range, 0,
                "{method} on {}: {in_range} allocation(s) in run_range_rgb",
                preset.id
            );
            assert_eq!(accumulator.walks(), WALKS);
            *checked.entry(method.name()).or_default() += 1;
        }
    }
    // Every method but analytic sampling (homogeneous media only) and the light methods (they
    // need a light, which no chromatic preset has) runs on the RGB cloud.
    assert_every_method_ran(
        &checked,
        Method::ALL
            .iter()
            .copied()
            .filter(|&method| method != Method::Analytic && method.info().family != Family::Light),
        CHROMATIC_PRESETS,
    );
}

#[test]
fn the_counter_counts_a_traced_walk() {
    let scene = PRESETS[0].scene().unwrap();
    let setup = Arc::new(scene.setup(&RunOptions::default()).unwrap());
    let prepared = Method::Ratio.prepare(&setup).unwrap();
    let traced = allocations_in(|| {
        let mut events: Vec<Event> = Vec::new();
        prepared.walk(&mut walk_rng(1, 0), &mut events);
        black_box(&events);
    });
    assert!(traced > 0, "a traced walk must allocate its event list");
}
