#![forbid(unsafe_code)]
//! OpenVDB files read in a child process. The reader (vdb-rs, with the Blosc C library) aborts
//! the process on some damaged files (an allocation of a size read from the file) and decodes
//! Blosc blocks in C: a child `nullscope vdb-to-vol` reads the file and writes the grid as a
//! `.vol`, which this process reads with its own reader. A crash, a hang or a refusal of the
//! child is one line of error here; nothing the file does reaches the app or the command line.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nullscope_core::grid::DensityGrid;

/// The longest the child may take: a 256³ grid reads in well under a second.
const CHILD_TIMEOUT: Duration = Duration::from_secs(120);

/// The grid of OpenVDB file `path` (grid `grid_name`, default `density`), read in a child
/// process, taking at most `max_bytes` for its values; the error names the file.
pub fn load_vdb_isolated(
    path: &Path,
    grid_name: Option<&str>,
    max_bytes: u64,
) -> Result<DensityGrid, String> {
    let named = |what: String| format!("{}: {what}", path.display());
    let exe = std::env::current_exe().map_err(|error| named(format!("no reader: {error}")))?;
    static READS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let read = READS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!("nullscope-vdb-{}-{read}.vol", std::process::id()));
    let mut command = Command::new(exe);
    command
        .arg("vdb-to-vol")
        .arg(path)
        .arg(&out)
        .arg("--max-bytes")
        .arg(max_bytes.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(name) = grid_name {
        command.arg("--grid").arg(name);
    }
    let mut child = command
        .spawn()
        .map_err(|error| named(format!("the OpenVDB reader did not start: {error}")))?;
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if started.elapsed() > CHILD_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                let _ = std::fs::remove_file(&out);
                return Err(named(format!(
                    "the OpenVDB reader took more than {} s on it; the file is damaged or very large",
                    CHILD_TIMEOUT.as_secs()
                )));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(error) => return Err(named(format!("the OpenVDB reader: {error}"))),
        }
    };
    let mut stderr = String::new();
    if let Some(mut pipe) = child.stderr.take() {
        use std::io::Read as _;
        let _ = pipe.read_to_string(&mut stderr);
    }
    if !status.success() {
        let _ = std::fs::remove_file(&out);
        // The child's own one line (it names the file), or what became of it.
        let line = stderr
            .lines()
            .rev()
            .find(|line| line.starts_with("error: "))
            .map(|line| line.trim_start_matches("error: ").to_owned());
        return Err(line.unwrap_or_else(|| {
            named(format!(
                "the OpenVDB reader stopped on it ({status}): the file is damaged or of a kind it \
                 does not read"
            ))
        }));
    }
    let grid = nullscope_core::volume::load_vol(&out, max_bytes).map_err(|error| {
        named(format!(
            "the grid the OpenVDB reader wrote: {}",
            error.reason
        ))
    });
    let _ = std::fs::remove_file(&out);
    grid
}

/// `nullscope vdb-to-vol IN OUT`: the child's side. Reads the OpenVDB file in this process and
/// writes its grid as a `.vol`, atomically.
pub fn vdb_to_vol(
    input: &Path,
    output: &Path,
    grid_name: Option<&str>,
    max_bytes: u64,
) -> Result<(), String> {
    let grid = nullscope_core::volume::load_vdb(input, grid_name, max_bytes)
        .map_err(|error| error.to_string())?;
    let bytes = nullscope_core::volume::vol_bytes(&grid);
    let partial = output.with_extension("vol.partial");
    std::fs::write(&partial, bytes)
        .and_then(|()| std::fs::rename(&partial, output))
        .map_err(|error| format!("{}: {error}", output.display()))
}
