//! `nullscope check`: nullscope's own samples and the worked examples pass, each buggy example
//! fails with its bug named, a folder is graded, and bad input is an error with its line.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::{nullscope, stderr, stdout, temp_file};

const STEP: &str = "assets/scenes/step.json";

/// A fresh folder for one test's files.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nullscope-check-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn path_str(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 path")
}

/// `nullscope check … --json`, its exit status and its report.
fn check_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut all = vec!["check"];
    all.extend_from_slice(args);
    all.push("--json");
    let output = nullscope(&all);
    let status = output.status.code().expect("an exit status");
    let text = stdout(&output);
    let report = serde_json::from_str(text.trim())
        .unwrap_or_else(|error| panic!("{error}: {text} / {}", stderr(&output)));
    (status, report)
}

/// Runs the Python example with `extra` arguments into `out`.
fn python_example(out: &Path, extra: &[&str]) {
    let status = Command::new("python3")
        .arg("docs/examples/delta_tracker.py")
        .args(["--out", path_str(out)])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("python3 runs (it is needed for the worked example's test)");
    assert!(status.success(), "the Python example failed");
}

#[test]
fn passes_nullscopes_own_samples_of_each_form() {
    let dir = folder("own");
    for (scene, method, file) in [
        (STEP, "delta", "delta.csv"),
        ("assets/scenes/rgb-cloud.json", "spectral", "spectral.csv"),
        ("assets/scenes/rgb-cloud.json", "delta", "rgb-delta.csv"),
        (STEP, "ratio", "ratio.csv"),
        (
            "assets/scenes/point-light.json",
            "equiangular",
            "equiangular.csv",
        ),
    ] {
        let samples = dir.join(file);
        let output = nullscope(&[
            "run",
            scene,
            "--method",
            method,
            "--walks",
            "20000",
            "--seed",
            "4",
            "--samples",
            path_str(&samples),
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        let (status, report) = check_json(&[scene, path_str(&samples), "--method", method]);
        assert_eq!(status, 0, "{method} on {scene}: {report}");
        assert_eq!(report["verdict"], "pass", "{report}");
        assert_eq!(report["walks"], 20000);
        assert!(
            report["checks"]
                .as_array()
                .is_some_and(|checks| checks.len() >= 2)
        );
    }
    // The text form says each check, its bound and the verdict.
    let output = nullscope(&["check", STEP, path_str(&dir.join("delta.csv"))]);
    let text = stdout(&output);
    assert!(output.status.success(), "{text}");
    assert!(
        text.contains("pass  distances follow the free-path CDF"),
        "{text}"
    );
    assert!(text.contains("verdict: pass"), "{text}");
}

#[test]
fn passes_the_python_cpp_and_rust_examples() {
    let dir = folder("examples");
    let python = dir.join("python.csv");
    python_example(&python, &["--walks", "50000", "--seed", "11"]);
    let cpp = dir.join("cpp.csv");
    let binary = dir.join("delta_tracker_cpp");
    let built = Command::new("c++")
        .args([
            "-O2",
            "-std=c++17",
            "-o",
            path_str(&binary),
            "docs/examples/delta_tracker.cpp",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("a C++ compiler `c++` runs (it is needed for the worked example's test)");
    assert!(built.success());
    assert!(
        Command::new(&binary)
            .args(["50000", "12", path_str(&cpp)])
            .status()
            .expect("runs")
            .success()
    );
    let rust = dir.join("rust.csv");
    let binary = dir.join("delta_tracker_rs");
    let built = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
        .args([
            "-O",
            "-o",
            path_str(&binary),
            "docs/examples/delta_tracker.rs",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("rustc runs");
    assert!(built.success());
    assert!(
        Command::new(&binary)
            .args(["50000", "13", path_str(&rust)])
            .status()
            .expect("runs")
            .success()
    );
    for samples in [&python, &cpp, &rust] {
        let (status, report) = check_json(&[STEP, path_str(samples)]);
        assert_eq!(status, 0, "{}: {report}", samples.display());
        assert_eq!(report["verdict"], "pass");
    }
    // The escape indicator as estimates passes against delta tracking's variance.
    let estimates = dir.join("estimates.csv");
    python_example(
        &estimates,
        &["--walks", "50000", "--seed", "14", "--estimates"],
    );
    let (status, report) = check_json(&[STEP, path_str(&estimates), "--method", "delta"]);
    assert_eq!(status, 0, "{report}");
}

#[test]
fn fails_each_buggy_example_and_names_its_bug() {
    let dir = folder("bugs");
    for (bug, kind, estimates) in [
        ("all-real", "all-real", false),
        ("not-bounding", "not-bounding", false),
        ("local-step", "local-step", false),
        ("ray-marching", "ray-marching", false),
        ("missing-albedo", "all-scatter", false),
        ("doubled-albedo", "doubled-albedo", false),
        ("t-reported", "transmittance-reported", true),
    ] {
        let samples = dir.join(format!("{bug}.csv"));
        let mut extra = vec!["--walks", "100000", "--seed", "21", "--bug", bug];
        if estimates {
            extra.push("--estimates");
        }
        python_example(&samples, &extra);
        let mut args = vec![STEP, path_str(&samples)];
        if estimates {
            args.extend(["--method", "delta"]);
        }
        let (status, report) = check_json(&args);
        assert_eq!(status, 3, "{bug}: {report}");
        assert_eq!(report["verdict"], "fail", "{bug}");
        let diagnosis = &report["diagnosis"];
        assert_eq!(diagnosis["kind"], kind, "{bug}: {diagnosis}");
        assert_eq!(diagnosis["fits"], true, "{bug}: {diagnosis}");
    }
    // The fitted parameters are the planted ones: a majorant of 2.0, a step of 0.3.
    let (_, report) = check_json(&[STEP, path_str(&dir.join("not-bounding.csv"))]);
    let sigma_maj = report["diagnosis"]["alternative"]["value"]
        .as_f64()
        .expect("μ̄");
    assert!((sigma_maj - 2.0).abs() < 0.05, "{sigma_maj}");
    let (_, report) = check_json(&[STEP, path_str(&dir.join("ray-marching.csv"))]);
    let step = report["diagnosis"]["alternative"]["value"]
        .as_f64()
        .expect("h");
    assert!((step - 0.3).abs() < 0.01, "{step}");
    // The text names the bug.
    let output = nullscope(&["check", STEP, path_str(&dir.join("all-real.csv"))]);
    assert_eq!(output.status.code(), Some(3));
    let text = stdout(&output);
    assert!(
        text.contains("diagnosis: every tentative collision is real"),
        "{text}"
    );
    assert!(
        stderr(&output).contains("check(s) fail"),
        "{}",
        stderr(&output)
    );

    // Grading the folder: one row per file, exit 3 as some fail. `--method` says what the
    // estimates follow (delta tracking's escape indicator).
    let good = dir.join("good.csv");
    python_example(&good, &["--walks", "20000", "--seed", "22"]);
    let output = nullscope(&[
        "check",
        STEP,
        "--grade",
        path_str(&dir),
        "--method",
        "delta",
    ]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("good.csv"), "{text}");
    assert!(text.contains("1 of 8 file(s) pass"), "{text}");
    let all_real = text
        .lines()
        .find(|line| line.starts_with("all-real.csv"))
        .expect("a row");
    assert!(
        all_real.contains("fail") && all_real.contains("every tentative collision is real"),
        "{all_real}"
    );
    let output = nullscope(&[
        "check",
        STEP,
        "--grade",
        path_str(&dir),
        "--json",
        "-m",
        "delta",
    ]);
    let table: serde_json::Value = serde_json::from_str(stdout(&output).trim()).expect("JSON");
    let files = table["files"].as_array().expect("files");
    assert_eq!(files.len(), 8);
    assert!(
        files
            .iter()
            .any(|row| row["file"] == "good.csv" && row["verdict"] == "pass")
    );
}

#[test]
fn bad_samples_are_errors_that_name_the_line() {
    let bad = temp_file(
        "check-bad.csv",
        "distance,weight,event\n0.5,1,scattering\n0.7,1,bounce\n",
    );
    let output = nullscope(&["check", STEP, path_str(&bad)]);
    assert_eq!(output.status.code(), Some(2));
    let error = stderr(&output);
    assert!(
        error.contains("line 3") && error.contains("bounce"),
        "{error}"
    );
    let output = nullscope(&["check", STEP, "/no/such/file.csv"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("cannot read"),
        "{}",
        stderr(&output)
    );
    let output = nullscope(&["check", STEP]);
    assert_eq!(
        output.status.code(),
        Some(2),
        "a samples file or --grade is required"
    );
}

/// `check --trace`: every kind of contradiction, counted and listed with its line, exit 3; a
/// right trace passes.
#[test]
fn a_trace_gets_every_contradiction_with_its_line() {
    let trace = temp_file(
        "check-trace.csv",
        "walk,t,event,u,sigma_maj,sigma_t,weight\n\
         0,0.5,null,0.9,3.5,0.6,1\n\
         0,0.7,null,0.9,3.5,3.1,1\n\
         0,1.2,null,0.1,3.5,3.1,1\n\
         0,4,escape,,,,1\n\
         1,0.5,null,0.99,0.5,0.6,1\n\
         1,0.4,null,0.9,3.5,0.6,1\n\
         1,0.8,null,0.9,3.5,0.6,0.5\n\
         1,4.5,null,0.9,3.5,,1\n\
         2,0.5,absorption,0.1,3.5,0.6,1\n\
         2,0.9,null,0.9,3.5,0.6,1\n",
    );
    let (status, report) = check_json(&[STEP, "--trace", path_str(&trace), "--method", "delta"]);
    assert_eq!(status, 3, "{report}");
    assert_eq!(report["verdict"], "fail");
    let kinds: Vec<&str> = report["contradictions"]
        .as_array()
        .expect("contradictions")
        .iter()
        .map(|c| c["kind"].as_str().expect("a kind"))
        .collect();
    for kind in [
        "lookup",
        "majorant_below",
        "decision",
        "off_ray",
        "backwards",
        "weight",
        "after_end",
    ] {
        assert!(kinds.contains(&kind), "{kind} in {kinds:?}");
    }
    let output = nullscope(&["check", STEP, "--trace", path_str(&trace), "-m", "delta"]);
    let text = stdout(&output);
    assert!(
        text.contains("line 3 (walk 0, event 2): μt = 3.1 "),
        "{text}"
    );
    assert!(text.contains("verdict: fail"), "{text}");
    // The Python example's own trace passes; its lookup bug is found.
    let dir = folder("trace");
    let right = dir.join("right.csv");
    python_example(
        &dir.join("samples.csv"),
        &["--walks", "50", "--trace", path_str(&right)],
    );
    let (status, report) = check_json(&[STEP, "--trace", path_str(&right), "-m", "delta"]);
    assert_eq!(status, 0, "{report}");
    let wrong = dir.join("wrong.csv");
    python_example(
        &dir.join("samples.csv"),
        &[
            "--walks",
            "50",
            "--bug",
            "lookup-offset",
            "--trace",
            path_str(&wrong),
        ],
    );
    let (status, report) = check_json(&[STEP, "--trace", path_str(&wrong), "-m", "delta"]);
    assert_eq!(status, 3);
    assert!(
        report["contradictions"]
            .as_array()
            .is_some_and(|all| all.iter().any(|c| c["kind"] == "lookup")),
        "{report}"
    );
}
