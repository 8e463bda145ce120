//! The shipped cloud (`assets/volumes/cloud.vol`): the exact transmittance along rays through it
//! against an independent quadrature of the trilinear lookup, and every exact free-path and
//! transmittance estimator through it against that answer.

mod common;

use std::path::PathBuf;

use common::{WALKS, run, setup};
use nullscope_core::Reference;
use nullscope_core::grid::{DensityGrid, Ray};
use nullscope_core::methods::Method;
use nullscope_core::quadrature::integrate;
use nullscope_core::scene::{Preset, Scene};
use nullscope_core::volume::{DEFAULT_MAX_GRID_BYTES, VolumeMajorant, load_vol, scene_of_ray};

fn cloud() -> DensityGrid {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/volumes/cloud.vol");
    load_vol(&path, DEFAULT_MAX_GRID_BYTES).expect("the shipped cloud loads")
}

/// Rays of every kind: the preset diagonal, axis-aligned ones, one that starts inside, one that
/// grazes a face, one along a row of voxel centres.
const RAYS: [(&str, &str); 6] = [
    ("the preset diagonal", "-1,-1,-1:1,1,1"),
    ("along x", "-1.5,0.013,-0.07:1.5,0.013,-0.07"),
    ("starts inside", "0.1,-0.2,0.05:1.7,0.9,-1.3"),
    ("grazes the x = 1 face", "1,-1.3,-0.4:1,1.2,0.6"),
    (
        "along voxel centres",
        "-1,0.015625,0.046875:1,0.015625,0.046875",
    ),
    ("oblique and long", "-3,-0.4,0.9:3,0.6,-0.8"),
];

#[test]
fn the_exact_transmittance_is_an_independent_quadrature_of_the_lookup() {
    let grid = cloud();
    let base = Preset::default_file().expect("the default scene");
    for (name, text) in RAYS {
        let ray = Ray::parse(text).expect("a ray");
        let volume = scene_of_ray(&grid, &ray, 1.0, VolumeMajorant::Grid(16), &base)
            .expect("the scene of the ray");
        let scene = Scene::new(volume.file).expect("a valid scene");
        let exact = Reference::new(&setup(&scene)).expect("grey").transmittance;
        // Gauss–Kronrod on the lookup itself, knowing nothing of the pieces: in slices of a
        // hundredth of a voxel's width or so, so that each kink is inside a slice of its own.
        let clipped = grid.clip(&ray).expect("the ray hits the box");
        let slices = 4096;
        let width = clipped.length / f64::from(slices);
        let tau: f64 = (0..slices)
            .map(|k| {
                let a = width * f64::from(k);
                integrate(|t| grid.lookup(clipped.point(t), 0), a, a + width, 1e-15).value
            })
            .sum();
        let quadrature = (-tau).exp();
        assert!(
            (exact - quadrature).abs() <= 1e-9 * quadrature,
            "{name}: exact T {exact}, quadrature {quadrature} (relative {:e})",
            (exact - quadrature).abs() / quadrature
        );
    }
}

#[test]
fn every_exact_estimator_through_the_cloud_agrees_with_the_exact_answer() {
    let grid = cloud();
    let base = Preset::default_file().expect("the default scene");
    let ray = Ray::parse(RAYS[0].1).expect("a ray");
    for majorant in [
        VolumeMajorant::Global,
        VolumeMajorant::Grid(16),
        VolumeMajorant::Fitted(32),
    ] {
        let volume = scene_of_ray(&grid, &ray, 1.0, majorant, &base).expect("the scene");
        let scene = Scene::new(volume.file).expect("a valid scene");
        let setup = setup(&scene);
        let exact = Reference::new(&setup).expect("grey").transmittance;
        for (index, method) in [
            Method::Regular,
            Method::Delta,
            Method::Decomposition,
            Method::Ratio,
            Method::ResidualRatio,
            Method::NextFlightRatio,
            Method::PseriesRatio,
            Method::PseriesCmf,
            Method::UnbiasedRayMarching,
        ]
        .into_iter()
        .enumerate()
        {
            let walks = run(method, &setup, 7 + index as u64, WALKS);
            let estimate = &walks.estimate;
            assert!(
                (estimate.mean - exact).abs() <= 4.0 * estimate.std_error(),
                "{} under {majorant:?}: {} ± {} against {exact}",
                method.name(),
                estimate.mean,
                estimate.std_error()
            );
        }
    }
}
