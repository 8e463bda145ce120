//! The command line, run as a user would run it.

mod check;
mod volume;

use std::path::PathBuf;
use std::process::{Command, Output};

pub(crate) fn nullscope(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nullscope"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .expect("the binary runs")
}

/// A command line's words, as a shell splits one with no quotes.
fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

pub(crate) fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub(crate) fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nullscope-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, contents).expect("write");
    path
}

pub(crate) fn json_report(args: &[&str]) -> serde_json::Value {
    let output = nullscope(args);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert_eq!(
        text.trim().lines().count(),
        1,
        "exactly one JSON object: {text}"
    );
    serde_json::from_str(text.trim()).expect("valid JSON")
}

#[test]
pub(crate) fn json_report_has_the_documented_keys() {
    let report = json_report(&words(
        "run assets/scenes/step.json --method delta --walks 20000 --seed 3 --json",
    ));
    assert_eq!(report["scene"], "Step over fog");
    assert_eq!(report["method"], "delta");
    assert_eq!(report["walks"], 20000);
    assert_eq!(report["seed"], 3);
    let exact = report["transmittance"]["exact"].as_f64().expect("exact T");
    assert!((exact - (-5.7f64).exp()).abs() < 1e-12);
    for key in ["estimate", "std_error"] {
        assert!(report["transmittance"][key].is_f64(), "{key}");
    }
    assert!(
        (report["variance"]["exact"].as_f64().expect("T(1-T)") - exact * (1.0 - exact)).abs()
            < 1e-12
    );
    assert!(report["variance"]["estimate"].is_f64());
    // The variance's reliability and the distance from exact in both units.
    let variance = &report["variance"];
    assert_eq!(variance["reliable"], true, "{variance}");
    assert!(variance["reason"].is_null());
    for key in [
        "variance_of_variance",
        "largest_share",
        "sigmas_off",
        "sigmas_off_exact",
    ] {
        assert!(variance[key].is_f64(), "{key}: {variance}");
    }
    let estimate = report["transmittance"]["estimate"].as_f64().expect("T");
    let exact_sigma = (exact * (1.0 - exact) / 20000.0).sqrt();
    let z = variance["sigmas_off_exact"].as_f64().expect("z");
    assert!((z - (estimate - exact) / exact_sigma).abs() < 1e-9, "{z}");
    for key in [
        "tentative_per_walk",
        "lookups_per_walk",
        "expected_tentative_per_walk",
    ] {
        assert!(report["cost"][key].is_f64(), "{key}");
    }
    assert_eq!(report["majorant"]["bounding"], true);
    assert_eq!(report["majorant"]["integral"], 14.0);
    let efficiency = report["majorant"]["efficiency"]
        .as_f64()
        .expect("efficiency");
    assert!((efficiency - 5.7 / 14.0).abs() < 1e-12);
    assert_eq!(report["warnings"], serde_json::json!([]));
}

#[test]
fn exact_fields_are_null_without_a_closed_form() {
    let report = json_report(&words(
        "run assets/scenes/thin-spike.json -m pseries-cumulative -n 5000 --json",
    ));
    assert!(report["variance"]["exact"].is_null());
    assert!(report["cost"]["expected_tentative_per_walk"].is_null());
    // Ray marching has its own: its walks escape with probability exp(−Σ μt(midpoint)·h), whose
    // variance is p(1 − p); its warning says by how much that is off T(L).
    let report = json_report(&words(
        "run assets/scenes/thin-spike.json -m ray-marching -n 5000 --json",
    ));
    assert!(report["variance"]["exact"].is_f64());
    assert!(report["cost"]["expected_tentative_per_walk"].is_f64());
    assert!(
        report["warnings"][0]
            .as_str()
            .expect("warning")
            .starts_with("ray marching's T(L) is biased by")
    );
}

#[test]
fn the_same_seed_gives_the_same_numbers_on_any_thread_count() {
    let base = [
        "run",
        "assets/scenes/smooth-cloud.json",
        "-m",
        "weighted-delta",
        "-n",
        "30000",
        "--json",
    ];
    let one = json_report(&[&base[..], &["--threads", "1"]].concat());
    let two = json_report(&[&base[..], &["--threads", "2"]].concat());
    assert_eq!(one["transmittance"], two["transmittance"]);
    assert_eq!(one["variance"], two["variance"]);
    assert_eq!(one["cost"], two["cost"]);
    let output = Command::new(env!("CARGO_BIN_EXE_nullscope"))
        .args(base)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("runs");
    let env_one: serde_json::Value = serde_json::from_slice(&output.stdout).expect("json");
    assert_eq!(env_one["transmittance"], one["transmittance"]);
}

#[test]
fn samples_are_written_one_row_per_walk() {
    let path = std::env::temp_dir().join(format!("nullscope-samples-{}.csv", std::process::id()));
    let output = nullscope(&[
        "run",
        "assets/scenes/non-bounding.json",
        "-m",
        "weighted-delta",
        "-n",
        "3000",
        "--samples",
        path.to_str().expect("utf-8 path"),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = std::fs::read_to_string(&path).expect("samples written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("distance,weight,event"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3000);
    let mut weighted = 0.0;
    for row in &rows {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), 3, "{row}");
        let distance: f64 = fields[0].parse().expect("distance");
        let weight: f64 = fields[1].parse().expect("weight");
        assert!((0.0..=4.0).contains(&distance));
        assert!(
            ["absorption", "scattering", "escape"].contains(&fields[2]),
            "{row}"
        );
        if fields[2] == "escape" {
            weighted += weight;
        }
    }
    // The weighted escape rows are the report's T(L) estimate.
    let report = json_report(&words(
        "run assets/scenes/non-bounding.json -m weighted-delta -n 3000 --json",
    ));
    let estimate = report["transmittance"]["estimate"]
        .as_f64()
        .expect("estimate");
    assert!((weighted / 3000.0 - estimate).abs() < 1e-9);
    std::fs::remove_file(&path).ok();
}

#[test]
fn methods_lists_every_method() {
    let output = nullscope(&["methods"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    // A method's row is `  name  summary`, indented by two spaces; its settings are indented
    // further, and the headers of the families not at all.
    let rows: Vec<(&str, &str)> = text
        .lines()
        .filter_map(|line| line.strip_prefix("  "))
        .filter(|row| !row.starts_with(' '))
        .map(|row| {
            row.split_once(' ')
                .map_or((row, ""), |(name, summary)| (name, summary.trim()))
        })
        .collect();
    let listed: Vec<&str> = rows.iter().map(|&(name, _)| name).collect();
    for &method in nullscope_core::Method::ALL {
        let name = method.name();
        let found: Vec<&str> = rows
            .iter()
            .filter(|&&(listed, _)| listed == name)
            .map(|&(_, summary)| summary)
            .collect();
        assert_eq!(
            found.len(),
            1,
            "{name} is listed {} times:\n{text}",
            found.len()
        );
        assert_eq!(found[0], method.info().summary, "{name}'s summary:\n{text}");
    }
    for name in &listed {
        assert!(
            nullscope_core::Method::ALL
                .iter()
                .any(|method| method.name() == *name),
            "`{name}` is listed but is no method:\n{text}"
        );
    }
    assert_eq!(
        listed.len(),
        nullscope_core::Method::ALL.len(),
        "{listed:?}"
    );
}

#[test]
fn ron_scenes_load_like_json() {
    let ron = r#"(
        name: "Step over fog",
        length: 4.0,
        extinction: [
            piecewise_linear([(0.0, 0.5), (1.0, 0.5), (1.0, 3.0), (2.5, 3.0), (2.5, 0.2), (4.0, 0.2)]),
            homogeneous(0.1),
        ],
        albedo: 0.8,
        majorant: constant(3.5),
        control: constant(0.3),
    )"#;
    let path = temp_file("step.ron", ron);
    let from_ron = json_report(&[
        "run",
        path.to_str().expect("path"),
        "-m",
        "ratio",
        "-n",
        "5000",
        "--json",
    ]);
    let from_json = json_report(&words(
        "run assets/scenes/step.json -m ratio -n 5000 --json",
    ));
    assert_eq!(from_ron["transmittance"], from_json["transmittance"]);
}

/// Bad input: exit status 2, and one line on stderr naming the file, the field and the problem.
pub(crate) fn assert_bad_input(args: &[&str], expected: &[&str]) {
    let output = nullscope(args);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{args:?}: {}",
        stderr(&output)
    );
    let message = stderr(&output);
    assert_eq!(message.trim_end().lines().count(), 1, "one line: {message}");
    for part in expected {
        assert!(message.contains(part), "`{message}` lacks `{part}`");
    }
}

#[test]
fn bad_input_exits_with_status_2_and_one_line() {
    let negative = temp_file(
        "negative.json",
        r#"{"length": 1, "extinction": [{"homogeneous": -1}]}"#,
    );
    assert_bad_input(
        &["run", negative.to_str().expect("path"), "-m", "delta"],
        &["negative.json", "extinction[0].homogeneous", "must be ≥ 0"],
    );
    // The cause is said once: the path's error shows its cause in its own text and does not
    // hand it on as a source to be printed again.
    let message = stderr(&nullscope(&[
        "run",
        negative.to_str().expect("path"),
        "-m",
        "delta",
    ]));
    assert_eq!(message.matches("must be ≥ 0").count(), 1, "{message}");
    let malformed = temp_file("malformed.json", r#"{"length": 1, "extinction": [}"#);
    assert_bad_input(
        &["run", malformed.to_str().expect("path"), "-m", "delta"],
        &["malformed.json", "line 1"],
    );
    let zero = temp_file("zero.ron", "(length: 0.0, extinction: [homogeneous(1.0)])");
    assert_bad_input(
        &["run", zero.to_str().expect("path"), "-m", "delta"],
        &["zero.ron", "length", "greater than 0"],
    );
    assert_bad_input(
        &["run", "assets/scenes/non-bounding.json", "-m", "delta"],
        &[
            "non-bounding.json",
            "needs a bounding majorant",
            "[1.106, 1.294]",
        ],
    );
    assert_bad_input(
        &["run", "assets/scenes/step.json", "-m", "woodcock"],
        &["--method", "unknown method `woodcock`"],
    );
    assert_bad_input(
        &["run", "assets/scenes/step.json", "-m", "analytic"],
        &["step.json", "analytic", "homogeneous"],
    );
    assert_bad_input(
        &["run", "no/such/scene.json", "-m", "delta"],
        &["no/such/scene.json"],
    );
    assert_bad_input(
        &["run", "Cargo.toml", "-m", "delta"],
        &["Cargo.toml", ".json or .ron"],
    );
    assert_bad_input(
        &words("run assets/scenes/step.json -m ray-marching --step 0"),
        &["step", "must be > 0"],
    );
}

#[test]
fn allow_bias_runs_with_a_warning() {
    let output = nullscope(&words(
        "run assets/scenes/non-bounding.json -m delta -n 2000 --allow-bias",
    ));
    assert!(output.status.success());
    assert!(
        stderr(&output)
            .contains("warning: majorant does not bound on [1.106, 1.294]: delta is biased here")
    );
    assert!(stdout(&output).contains("NOT bounding"));
}

/// `nullscope open` checks its input before any window opens: bad input is the same one-line
/// error with exit status 2 as for `nullscope run`.
#[cfg(feature = "gui")]
#[test]
fn open_refuses_bad_input_before_opening_a_window() {
    let output = nullscope(&["open", "no/such/scene.json"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("no/such/scene.json"),
        "{}",
        stderr(&output)
    );
    let output = nullscope(&["open", "step", "--method", "woodcock"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("--method: unknown method `woodcock`"),
        "{}",
        stderr(&output)
    );
    let bad = temp_file("bad.csv", "t,mu\n0,1\n1,-2\n");
    let output = nullscope(&["open", bad.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("bad.csv"), "{}", stderr(&output));
    // A damaged link, and one of a newer format, are refused saying so.
    let output = nullscope(&["open", "nullscope:#scene=1.not*base64"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("damaged"), "{}", stderr(&output));
    // A link's options are checked as a file's are.
    let link = stdout(&nullscope(&["link", "step"]));
    let output = nullscope(&["open", link.trim(), "--after=-1"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("--after"), "{}", stderr(&output));
    let output = nullscope(&["open", "step", "--zoom", "9"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("--zoom"), "{}", stderr(&output));
    for workers in ["0", "65"] {
        let output = nullscope(&["open", "step", "--workers", workers]);
        assert_eq!(output.status.code(), Some(2));
        assert!(stderr(&output).contains("--workers"), "{}", stderr(&output));
    }
    let output = nullscope(&["open", "step", "--export-png", "x.png", "--after=-1"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("--after"), "{}", stderr(&output));
    let output = nullscope(&["open", "https://example.org/#scene=9.abc"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("format 9"), "{}", stderr(&output));
}

#[test]
fn run_reads_a_renderers_csv_profile() {
    let csv = temp_file("dump.csv", "t,mu\n0,0.5\n1,2.0\n2,0.5\n3,0.1\n");
    let report = json_report(&[
        "run",
        csv.to_str().expect("utf-8 path"),
        "-m",
        "ratio",
        "-n",
        "20000",
        "--json",
    ]);
    assert_eq!(report["scene"], "Imported profile");
    // τ = ∫μt over the three linear pieces: (0.5 + 2)/2 + (2 + 0.5)/2 + (0.5 + 0.1)/2 = 2.8.
    let exact = report["transmittance"]["exact"].as_f64().expect("exact");
    assert!((exact - (-2.8f64).exp()).abs() < 1e-12, "{exact}");
    assert_eq!(report["majorant"]["bounding"], true);
    assert_bad_input(
        &[
            "run",
            temp_file("bad.csv", "t,mu\n0,1\n1,x\n")
                .to_str()
                .expect("utf-8"),
            "-m",
            "delta",
        ],
        &["bad.csv", "line 3"],
    );
}

#[test]
fn every_method_setting_is_a_flag_of_run() {
    let help = stdout(&nullscope(&["run", "--help"]));
    for flag in ["--step", "--component-cells"] {
        assert!(help.contains(flag), "`run --help` lacks {flag}:\n{help}");
    }
    let fine = json_report(&words(
        "run assets/scenes/overlapping.json -m overlapping --component-cells 4 -n 20000 --json",
    ));
    let coarse_cost = fine["cost"]["tentative_per_walk"].as_f64().expect("cost");
    let default = json_report(&words(
        "run assets/scenes/overlapping.json -m overlapping -n 20000 --json",
    ));
    let default_cost = default["cost"]["tentative_per_walk"]
        .as_f64()
        .expect("cost");
    // Four cells fit each component more loosely than 32: more null collisions per walk.
    assert!(
        coarse_cost > default_cost,
        "4 cells: {coarse_cost}, default: {default_cost}"
    );
    assert_bad_input(
        &words("run assets/scenes/overlapping.json -m overlapping --component-cells 0"),
        &["component-cells", "whole number between 1 and"],
    );
}

#[test]
fn thread_counts_are_bounded() {
    let start = std::time::Instant::now();
    assert_bad_input(
        &words("run assets/scenes/step.json -m delta --threads 100000"),
        &["--threads", "between 1 and 1024", "100000"],
    );
    assert!(
        start.elapsed().as_secs() < 10,
        "refused only after {:?}",
        start.elapsed()
    );
}

#[test]
fn unwritable_sample_paths_exit_with_status_1_and_name_the_path() {
    let folder = std::env::temp_dir();
    let missing = folder
        .join(format!("nullscope-missing-{}", std::process::id()))
        .join("s.csv");
    for path in [
        folder.to_str().expect("utf-8"),
        missing.to_str().expect("utf-8"),
    ] {
        let output = nullscope(&[
            "run",
            "assets/scenes/step.json",
            "-m",
            "delta",
            "-n",
            "10",
            "--samples",
            path,
        ]);
        assert_eq!(output.status.code(), Some(1), "{path}: {}", stderr(&output));
        let message = stderr(&output);
        assert_eq!(message.trim().lines().count(), 1, "{message}");
        assert!(
            message.contains(path) && message.contains("cannot create"),
            "{message}"
        );
    }
}

#[test]
fn ctrl_c_ends_a_long_run_with_its_partial_result() {
    // τ̄ = 2·10⁵ tentative collisions per walk: 10⁵ walks would take minutes.
    let scene = temp_file(
        "long.json",
        r#"{"length": 1000.0, "extinction": [{"homogeneous": 0.001}], "majorant": {"constant": 200.0}}"#,
    );
    let child = Command::new(env!("CARGO_BIN_EXE_nullscope"))
        .args([
            "run",
            scene.to_str().expect("utf-8"),
            "-m",
            "ratio",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let start = std::time::Instant::now();
    let output = child.wait_with_output().expect("the run ends");
    assert!(
        start.elapsed().as_secs() < 10,
        "stopped only after {:?}",
        start.elapsed()
    );
    assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
    let text = stdout(&output);
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    let report: serde_json::Value = serde_json::from_str(text.trim()).expect("valid JSON");
    assert_eq!(report["interrupted"], true);
    let walks = report["walks"].as_u64().expect("walks");
    assert!(walks > 0 && walks < 100_000, "{walks} walks");
    // The partial estimate is still an estimate of T(L) = exp(−1).
    let estimate = report["transmittance"]["estimate"]
        .as_f64()
        .expect("estimate");
    let std_error = report["transmittance"]["std_error"]
        .as_f64()
        .expect("error");
    assert!(
        (estimate - (-1.0f64).exp()).abs() <= 4.0 * std_error + 1e-12,
        "{report}"
    );
    assert!(
        stderr(&output).contains("interrupted after"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn the_app_without_a_display_says_so_in_one_line() {
    if !cfg!(feature = "gui") || cfg!(target_os = "macos") || cfg!(windows) {
        return;
    }
    let output = Command::new(env!("CARGO_BIN_EXE_nullscope"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("the binary runs");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let message = stderr(&output);
    assert_eq!(message.trim().lines().count(), 1, "{message}");
    assert!(
        message.contains("no display") && message.contains("DISPLAY"),
        "{message}"
    );
}

#[test]
fn chromatic_scenes_report_each_channel_next_to_its_exact_value() {
    let report = json_report(&words(
        "run assets/scenes/rgb-cloud.json --method spectral --scheme history --walks 100000 --json",
    ));
    let channels = report["channels"].as_array().expect("channels");
    assert_eq!(channels.len(), 3);
    let mut exact_mean = 0.0;
    for (channel, name) in channels.iter().zip(["r", "g", "b"]) {
        assert_eq!(channel["channel"], name);
        let t = &channel["transmittance"];
        let (estimate, error) = (
            t["estimate"].as_f64().unwrap(),
            t["std_error"].as_f64().unwrap(),
        );
        let exact = t["exact"].as_f64().expect("exact T per channel");
        assert!(
            (estimate - exact).abs() <= 4.0 * error,
            "{name}: {estimate} ± {error} vs {exact}"
        );
        assert!(channel["scattering"]["exact"].is_f64());
        exact_mean += exact / 3.0;
    }
    let mean = report["transmittance"]["exact"].as_f64().unwrap();
    assert!((mean - exact_mean).abs() < 1e-15);
    // The text form has a line per channel.
    let output = nullscope(&words(
        "run assets/scenes/rgb-cloud.json --method hero --walks 2000",
    ));
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    for name in ["channel r", "channel g", "channel b"] {
        assert!(text.contains(name), "{text}");
    }
    // A grey report has no `channels` key: it stays as it was.
    let grey = json_report(&words(
        "run assets/scenes/step.json --method ratio --walks 1000 --json",
    ));
    assert!(grey.get("channels").is_none());
    // A bad scheme is refused, naming the choices.
    let output = nullscope(&words(
        "run assets/scenes/rgb-cloud.json --method spectral --scheme best",
    ));
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("history"), "{}", stderr(&output));
}

#[test]
fn chromatic_samples_carry_a_weight_per_channel() {
    let path =
        std::env::temp_dir().join(format!("nullscope-rgb-samples-{}.csv", std::process::id()));
    let path_text = path.display().to_string();
    let output = nullscope(&[
        "run",
        "assets/scenes/rgb-cloud.json",
        "--method",
        "delta",
        "--walks",
        "500",
        "--samples",
        &path_text,
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = std::fs::read_to_string(&path).expect("samples written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("walk,distance,weight_r,weight_g,weight_b,event")
    );
    // Per-channel delta tracking: three samples a walk, each weighted in its own channel.
    let rows: Vec<Vec<&str>> = lines.map(|line| line.split(',').collect()).collect();
    assert_eq!(rows.len(), 1500);
    for (index, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (index / 3).to_string());
        let weights: Vec<f64> = row[2..5].iter().map(|w| w.parse().unwrap()).collect();
        let channel = index % 3;
        for (other, weight) in weights.iter().enumerate() {
            assert_eq!(*weight, if other == channel { 1.0 } else { 0.0 }, "{row:?}");
        }
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_light_scene_reports_single_scattering_beside_its_exact_value() {
    let report = json_report(&words(
        "run assets/scenes/point-light.json --method equiangular --walks 100000 --json",
    ));
    let s = &report["single_scattering"];
    let (estimate, error, exact) = (
        s["estimate"].as_f64().expect("estimate"),
        s["std_error"].as_f64().expect("std_error"),
        s["exact"].as_f64().expect("exact"),
    );
    assert!(
        (estimate - exact).abs() <= 4.0 * error,
        "{estimate} ± {error} vs {exact}"
    );
    assert!(s["exact_error"].as_f64().expect("exact_error") < 1e-9 * exact);
    assert!(
        s["relative_error_per_walk"]
            .as_f64()
            .expect("relative error")
            > 0.0
    );
    // No estimate of T(L) from a light method, but its exact value stays.
    assert!(report["transmittance"]["estimate"].is_null());
    assert!(report["transmittance"]["exact"].is_f64());
    // Settings of the light methods are flags; a scene without a light is refused in one line.
    let output = nullscope(&words(
        "run assets/scenes/point-light.json --method light-tracking --pdf drawn --walks 2000",
    ));
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stdout(&output).contains("L_ss"));
    let output = nullscope(&["run", "assets/scenes/step.json", "--method", "equiangular"]);
    assert_eq!(output.status.code(), Some(2));
    let message = stderr(&output);
    assert_eq!(message.trim().lines().count(), 1, "{message}");
    assert!(message.contains("\"light\""), "{message}");
}

#[test]
fn compare_prints_every_method_side_by_side() {
    let output = nullscope(&["compare", "assets/scenes/step.json", "-n", "5000", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let table: serde_json::Value = serde_json::from_str(&stdout(&output)).expect("one JSON object");
    let rows = table["rows"].as_array().expect("rows");
    assert!(rows.len() >= 10, "{} rows", rows.len());
    let delta = rows
        .iter()
        .find(|row| row["method"] == "delta")
        .expect("delta");
    assert_eq!(delta["relative_efficiency"], 1.0);
    // The row is `nullscope run`'s.
    let run = nullscope(&words(
        "run assets/scenes/step.json -m delta -n 5000 --json",
    ));
    let run: serde_json::Value = serde_json::from_str(&stdout(&run)).expect("one JSON object");
    assert_eq!(delta["estimate"], run["transmittance"]["estimate"]);
    assert_eq!(delta["variance"], run["variance"]["estimate"]);
    // The text form: a header, a row per method, and the methods left out.
    let text = stdout(&nullscope(&words(
        "compare assets/scenes/step.json -n 2000",
    )));
    assert!(text.contains("residual-ratio"), "{text}");
    assert!(text.contains("not run: analytic"), "{text}");
    // Bad input: status 2, one line.
    assert_bad_input(&["compare", "no/such/scene.json"], &["no/such/scene.json"]);
}

#[test]
fn sweep_prints_the_scale_and_the_cell_sweeps() {
    let output = nullscope(&words(
        "sweep assets/scenes/step.json --method delta -n 2000 --json",
    ));
    assert!(output.status.success(), "{}", stderr(&output));
    let sweep: serde_json::Value = serde_json::from_str(&stdout(&output)).expect("one JSON object");
    assert_eq!(sweep["scales"].as_array().map(Vec::len), Some(13));
    assert_eq!(sweep["cells"].as_array().map(Vec::len), Some(9));
    // The best scale is the tight one.
    let best = sweep["best_scale"].as_u64().expect("a best point") as usize;
    assert_eq!(sweep["scales"][best]["scale"], 1.0);
    let text = stdout(&nullscope(&words(
        "sweep assets/scenes/step.json -m ratio -n 2000 --crossing-weight 0.5",
    )));
    assert!(text.contains("majorant scale, at 1 cells"), "{text}");
    assert!(text.contains("<- best"), "{text}");
    assert_bad_input(
        &words("sweep assets/scenes/step.json -m delta --crossing-weight=-1"),
        &["--crossing-weight", "≥ 0"],
    );
}

#[test]
fn a_renderers_majorant_segments_replace_the_scenes_majorant() {
    let density = temp_file(
        "ray-density.csv",
        "t,mu\n0,0.5\n1,0.5\n1,3\n2.5,3\n2.5,0.2\n4,0.2\n",
    );
    let segments = temp_file(
        "ray-segments.csv",
        "t_min,t_max,sigma_maj\n0,0.7,0.6\n0.7,1.4,3.2\n1.4,2.6,3.1\n2.6,4,0.3\n",
    );
    let report = json_report(&[
        "run",
        density.to_str().expect("path"),
        "-m",
        "delta",
        "-n",
        "5000",
        "--majorant",
        segments.to_str().expect("path"),
        "--json",
    ]);
    let integral = 0.7 * 0.6 + 0.7 * 3.2 + 1.2 * 3.1 + 1.4 * 0.3;
    let measured = report["majorant"]["integral"].as_f64().expect("a number");
    assert!(
        (measured - integral).abs() < 1e-9,
        "{measured} vs {integral}"
    );
    assert_eq!(report["majorant"]["bounding"], true);
    // A gap: status 2, the file and the line named.
    let gap = temp_file("ray-gap.csv", "0,1,2\n1.5,4,2\n");
    assert_bad_input(
        &[
            "run",
            density.to_str().expect("path"),
            "-m",
            "delta",
            "--majorant",
            gap.to_str().expect("path"),
        ],
        &["--majorant", "ray-gap.csv", "line 2", "gap [1, 1.5]"],
    );
}

/// `nullscope link` prints a link that decodes to the scene and method it was given, on the
/// base it was given; bad input is refused with exit status 2.
#[test]
fn link_prints_a_link_that_restores_its_scene_and_method() {
    let output = nullscope(&words(
        "link step --method ratio --base https://example.org/nullscope/",
    ));
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(
        text.starts_with("https://example.org/nullscope/#scene=1."),
        "{text}"
    );
    let link = nullscope_core::link::SceneLink::parse(text.trim()).expect("decodes");
    let step = nullscope_core::Preset::find("step")
        .unwrap()
        .file()
        .unwrap();
    assert_eq!(link.scene, step);
    assert_eq!(link.method.as_deref(), Some("ratio"));
    // A scene file, on the native app's base.
    let output = nullscope(&["link", "assets/scenes/thin-spike.json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let link = nullscope_core::link::SceneLink::parse(stdout(&output).trim()).expect("decodes");
    assert!(stdout(&output).starts_with("nullscope:#scene=1."));
    assert_eq!(link.method, None);
    assert_eq!(
        link.scene,
        nullscope_core::load_scene(std::path::Path::new("assets/scenes/thin-spike.json"))
            .unwrap()
            .file
    );
    for bad in [
        &["link", "no/such/scene.json"][..],
        &["link", "step", "--method", "woodcock"],
    ] {
        let output = nullscope(bad);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{bad:?}: {}",
            stderr(&output)
        );
        assert!(stdout(&output).is_empty());
    }
}

#[test]
fn an_unreliable_variance_is_said_in_the_report_and_not_ranked_in_the_comparison() {
    // Free-path sampling toward a light 10⁻⁶ from the ray: its score peaks where almost no free
    // path ends, and 20 000 walks cannot see its variance.
    let scene = temp_file(
        "light-1e-6.json",
        r#"{"name": "light 1e-6", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 2.0, "distance": 1e-6, "intensity": 1.0}}"#,
    );
    let scene = scene.to_str().expect("a UTF-8 path");
    let args = [
        "run",
        scene,
        "--method",
        "light-delta",
        "--walks",
        "20000",
        "--seed",
        "3",
    ];
    let report = json_report(&[&args[..], &["--json"]].concat());
    assert_eq!(report["variance"]["reliable"], false);
    let reason = report["variance"]["reason"].as_str().expect("a reason");
    assert!(
        reason.contains("VOV") || reason.contains("one walk"),
        "{reason}"
    );
    let text = stdout(&nullscope(&args));
    assert!(text.contains("UNRELIABLE: "), "{text}");
    // The comparison: light-delta shows "unreliable" and is not ranked; equiangular is.
    let output = nullscope(&["compare", scene, "--walks", "20000", "--seed", "3"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let row = |method: &str| {
        text.lines()
            .find(|line| line.starts_with(&format!("{method} ")))
            .unwrap_or_else(|| panic!("no row {method}: {text}"))
            .to_owned()
    };
    assert!(
        row("light-delta").contains("variance unreliable: not ranked"),
        "{text}"
    );
    assert!(!row("equiangular").contains("unreliable"), "{text}");
    assert!(text.contains("sample variance unreliable"), "{text}");
    let json = json_report(&[
        "compare", scene, "--walks", "20000", "--seed", "3", "--json",
    ]);
    let rows = json["rows"].as_array().expect("rows");
    let light_delta = rows
        .iter()
        .find(|row| row["method"] == "light-delta")
        .expect("light-delta");
    assert_eq!(light_delta["efficiency_from"], "unreliable");
    assert!(light_delta["efficiency"].is_null());
}

#[test]
fn the_sweep_of_ratio_tracking_says_why_its_efficiency_rises_with_the_scale() {
    let output = nullscope(&words(
        "sweep assets/scenes/homogeneous.json --method ratio --walks 2000",
    ));
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(
        text.contains("Why efficiency rises with a looser majorant"),
        "{text}"
    );
    let json = json_report(&words(
        "sweep assets/scenes/homogeneous.json --method ratio --walks 2000 --json",
    ));
    // Homogeneous, μt = 0.8 over L = 2: the limit is 1/(T τ)², and every efficiency of the
    // scale sweep at or above the tight fit rises toward it, below it.
    let limit = json["loose_limit"]["efficiency"].as_f64().expect("a limit");
    let (tau, transmittance) = (1.6f64, (-1.6f64).exp());
    let expected = 1.0 / (transmittance * tau).powi(2);
    assert!(
        (limit - expected).abs() < 1e-9 * expected,
        "{limit} against {expected}"
    );
    let efficiencies: Vec<f64> = json["scales"]
        .as_array()
        .expect("scales")
        .iter()
        .filter(|point| point["scale"].as_f64().expect("scale") >= 1.0)
        .map(|point| point["efficiency"].as_f64().expect("efficiency"))
        .collect();
    assert!(
        efficiencies.windows(2).all(|pair| pair[0] < pair[1]),
        "{efficiencies:?}"
    );
    assert!(efficiencies.iter().all(|&e| e < limit), "{efficiencies:?}");
}
