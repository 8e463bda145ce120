//! A ray through a density grid from the command line: the shipped cloud's `.vol`, its exact
//! transmittance, the majorants renderers build, and the errors of bad files and rays.

use super::{assert_bad_input, json_report, nullscope, stderr, stdout};

/// The shipped cloud and its preset ray (README, the lesson).
const CLOUD: &str = "assets/volumes/cloud.vol";
const RAY: &str = "-1,-1,-1:1,1,1";

#[test]
fn ratio_tracking_through_the_cloud_agrees_with_its_exact_transmittance() {
    for majorant in ["grid", "global", "fitted"] {
        let report = json_report(&[
            "run",
            CLOUD,
            "--ray",
            RAY,
            "--volume-majorant",
            majorant,
            "--method",
            "ratio",
            "-n",
            "200000",
            "--json",
        ]);
        let transmittance = &report["transmittance"];
        let estimate = transmittance["estimate"].as_f64().expect("estimate");
        let exact = transmittance["exact"].as_f64().expect("exact");
        let std_error = transmittance["std_error"].as_f64().expect("std_error");
        assert!(
            (estimate - exact).abs() <= 4.0 * std_error,
            "{majorant}: {estimate} ± {std_error} against {exact}"
        );
        // The ray is the same whatever its majorant: the exact T does not move.
        assert!(
            (exact - 0.123_626).abs() < 1e-5,
            "{majorant}: exact T {exact}"
        );
        assert_eq!(report["majorant"]["bounding"], true, "{majorant}");
    }
}

#[test]
fn compare_on_a_grid_sets_the_majorants_renderers_build_side_by_side() {
    let output = nullscope(&["compare", CLOUD, "--ray", RAY, "-n", "2000"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    for row in [
        "global maximum",
        "majorant grid 16³",
        "majorant grid 64³",
        "fitted along the ray",
    ] {
        assert!(text.contains(row), "no `{row}` in {text}");
    }
    let output = nullscope(&["compare", CLOUD, "--ray", RAY, "-n", "2000", "--json"]);
    let value: serde_json::Value =
        serde_json::from_str(stdout(&output).trim()).expect("one JSON object");
    let rows = value["majorants"].as_array().expect("majorants");
    let integral = |index: usize| rows[index]["integral"].as_f64().expect("integral");
    // Finer structures waste less: ∫μ̄ falls from the global maximum to the 16³ grid to 64³.
    assert!(
        integral(0) > integral(1) && integral(1) > integral(2),
        "{rows:?}"
    );
    let cells = |index: usize| rows[index]["cells_crossed"].as_u64().expect("cells");
    assert!(
        cells(0) == 1 && cells(1) >= 16 && cells(2) > cells(1),
        "{rows:?}"
    );
    for row in rows {
        let efficiency = row["efficiency"].as_f64().expect("efficiency");
        assert!(efficiency > 0.0 && efficiency <= 1.0, "{row}");
        assert!(!row["methods"].as_array().expect("methods").is_empty());
    }
}

#[test]
fn bad_volume_files_and_rays_get_one_line_naming_what_is_wrong() {
    let dir = std::env::temp_dir().join(format!("nullscope-volume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("write");
        path.to_str().expect("path").to_owned()
    };
    let good = std::fs::read(CLOUD).expect("the cloud");
    let not_vol = write("not.vol", b"PK\x03\x04 a zip, say");
    assert_bad_input(
        &["run", &not_vol, "--ray", RAY, "-m", "delta"],
        &["not.vol", "not a Mitsuba .vol file"],
    );
    let truncated = write("truncated.vol", &good[..good.len() / 2]);
    assert_bad_input(
        &["run", &truncated, "--ray", RAY, "-m", "delta"],
        &["truncated.vol", "truncated"],
    );
    let mut huge = good[..48].to_vec();
    for at in [8, 12, 16] {
        huge[at..at + 4].copy_from_slice(&100_000_i32.to_le_bytes());
    }
    let huge = write("huge.vol", &huge);
    assert_bad_input(
        &["run", &huge, "--ray", RAY, "-m", "delta"],
        &["huge.vol", "more than"],
    );
    let mut big = good[..48].to_vec();
    for at in [8, 12, 16] {
        big[at..at + 4].copy_from_slice(&1000_i32.to_le_bytes());
    }
    let big = write("big.vol", &big);
    assert_bad_input(
        &[
            "run",
            &big,
            "--ray",
            RAY,
            "-m",
            "delta",
            "--max-grid-mb",
            "100",
        ],
        &["big.vol", "--max-grid-mb"],
    );
    let mut negative = good.clone();
    negative[48..52].copy_from_slice(&(-0.5_f32).to_le_bytes());
    let negative = write("negative.vol", &negative);
    assert_bad_input(
        &["run", &negative, "--ray", RAY, "-m", "delta"],
        &["negative.vol", "voxel (0, 0, 0)", "negative"],
    );
    assert_bad_input(
        &["run", CLOUD, "-m", "delta"],
        &["cloud.vol", "needs a ray"],
    );
    assert_bad_input(
        &["run", CLOUD, "--ray", "5,5,5:6,6,6", "-m", "delta"],
        &["cloud.vol", "misses"],
    );
    assert_bad_input(
        &["run", CLOUD, "--ray", "0,0,0:0,0,0", "-m", "delta"],
        &["cloud.vol", "no direction"],
    );
    assert_bad_input(
        &["run", CLOUD, "--ray", "0,0:1,1,1", "-m", "delta"],
        &["--ray", "three finite numbers"],
    );
    assert_bad_input(
        &[
            "run",
            "assets/scenes/step.json",
            "--ray",
            RAY,
            "-m",
            "delta",
        ],
        &["--ray", "not a density grid"],
    );
    assert_bad_input(
        &[
            "run",
            CLOUD,
            "--ray",
            RAY,
            "--majorant-grid",
            "0",
            "-m",
            "delta",
        ],
        &["majorant grid of 0³"],
    );
}

#[test]
fn the_cloud_as_openvdb_gives_the_same_exact_transmittance_as_its_vol() {
    let exact = |file: &str| {
        let report = json_report(&[
            "run", file, "--ray", RAY, "-m", "ratio", "-n", "1000", "--json",
        ]);
        report["transmittance"]["exact"].as_f64().expect("exact")
    };
    let (vol, vdb) = (exact(CLOUD), exact("assets/volumes/cloud.vdb"));
    // The .vdb keeps only the active voxels' box (padded by a voxel of background): the same
    // density everywhere, so the same optical depth to rounding.
    assert!((vol - vdb).abs() <= 1e-12 * vol, "{vol} against {vdb}");
}

#[test]
fn bad_openvdb_files_get_one_line_naming_what_is_wrong() {
    let dir = std::env::temp_dir().join(format!("nullscope-vdb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = std::fs::read("assets/volumes/cloud.vdb").expect("the cloud's .vdb");
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("write");
        path.to_str().expect("path").to_owned()
    };
    let not_vdb = write("not.vdb", b"VOL\x03 and more");
    assert_bad_input(
        &["run", &not_vdb, "--ray", RAY, "-m", "delta"],
        &["not.vdb", "not an OpenVDB file"],
    );
    assert_bad_input(
        &[
            "run",
            "assets/volumes/cloud.vdb",
            "--grid",
            "smoke",
            "--ray",
            RAY,
            "-m",
            "delta",
        ],
        &["cloud.vdb", "no grid named `smoke`", "`density`"],
    );
    for cut in [20, good.len() / 3, good.len() - 10] {
        let truncated = write("truncated.vdb", &good[..cut]);
        assert_bad_input(
            &["run", &truncated, "--ray", RAY, "-m", "delta"],
            &["truncated.vdb", "OpenVDB reader"],
        );
    }
}

/// Damaged `.vdb` files, 60 of them (bytes changed, or the file cut short, by a fixed seed):
/// each ends in a run or in one line naming the file, with status 2. The OpenVDB reader runs in a
/// child process; a file that makes it abort (an allocation of a size read from the file) is one
/// of these lines too, not a crash of `nullscope`.
#[test]
fn damaged_openvdb_files_end_in_a_run_or_one_line() {
    let dir = std::env::temp_dir().join(format!("nullscope-vdb-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = std::fs::read("assets/volumes/cloud.vdb").expect("the cloud's .vdb");
    let mut state = 0x2026_1225_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let (mut runs, mut refused) = (0, 0);
    for case in 0..60 {
        let mut bytes = good.clone();
        if case % 4 == 3 {
            bytes.truncate((next() % good.len() as u64) as usize);
        } else {
            for _ in 0..1 + next() % 3 {
                let at = (next() % bytes.len() as u64) as usize;
                bytes[at] = next() as u8;
            }
        }
        let path = dir.join(format!("case-{case}.vdb"));
        std::fs::write(&path, &bytes).expect("write");
        let path = path.to_str().expect("path").to_owned();
        let output = nullscope(&["run", &path, "--ray", RAY, "-m", "delta", "-n", "100"]);
        match output.status.code() {
            Some(0) => runs += 1,
            Some(2) => {
                let message = stderr(&output);
                assert_eq!(
                    message.trim_end().lines().count(),
                    1,
                    "case {case}: {message}"
                );
                assert!(message.contains(&format!("case-{case}.vdb")), "{message}");
                refused += 1;
            }
            other => panic!("case {case}: status {other:?}: {}", stderr(&output)),
        }
    }
    // Both ends are seen: damage the reader passes over (a value in a tile), and damage it
    // refuses.
    assert!(runs > 0 && refused > 0, "{runs} runs, {refused} refused");
}
