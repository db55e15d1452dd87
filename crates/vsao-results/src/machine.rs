//! The machine a run measured on: results.md's header (adapter, CPU, OS, date, commit, how
//! frames are timed) and, on a CPU adapter, its footer.

use std::fmt::Write;

use serde_json::json;

use crate::run::Run;

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

fn os_name() -> String {
    std::fs::read_to_string("/etc/os-release")
        .ok()
        .and_then(|s| s.lines().find_map(|l| l.strip_prefix("PRETTY_NAME=").map(|v| v.trim_matches('"').to_string())))
        .unwrap_or_else(|| std::env::consts::OS.to_string())
}

/// Today's UTC date, from the system clock (days since 1970 to a civil date, after Hinnant).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git").args(["rev-parse", "--short", "HEAD"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The machine and the timing method, in results.md and results.json.
pub fn header(run: &mut Run) {
    let adapter = run.r.context().adapter_label();
    let threads = rayon::current_num_threads();
    let cpu = cpu_model();
    let os = os_name();
    let date = utc_date();
    let commit = git_commit();
    run.data.insert(
        "machine".into(),
        json!({"adapter": adapter, "cpu": cpu, "threads": threads, "os": os, "date": date, "commit": commit, "quick": run.plan.quick}),
    );
    let md = &mut run.md;
    let _ = writeln!(md, "# Results\n");
    let _ = writeln!(
        md,
        "Written by `cargo run --release -p vsao-results` from one run on one machine; every number and plot below comes \
         from that run. Raw numbers: [results.json](results.json).\n"
    );
    if run.plan.quick {
        let _ = writeln!(md, "**This is a `--quick` run at toy sizes: a check that the generator works, not a measurement.**\n");
    }
    let _ = writeln!(md, "| | |\n|---|---|");
    let _ = writeln!(md, "| GPU adapter | {adapter} |");
    let _ = writeln!(md, "| CPU | {cpu}, {threads} threads (the reference's ray tracer) |");
    let _ = writeln!(md, "| OS | {os} |");
    let _ = writeln!(md, "| date | {date} |");
    if let Some(c) = commit {
        let _ = writeln!(md, "| commit | {c} |");
    }
    let _ = writeln!(
        md,
        "| timing | median of {} frames after {} warm-up frames; per stage, GPU timestamp queries and wall-clock (stages submitted one by one) |\n",
        run.plan.frames, run.plan.warmup
    );
    if adapter.contains("llvmpipe") {
        let _ = writeln!(
            md,
            "The adapter is Mesa's lavapipe, Vulkan on the CPU: the absolute times are a CPU's, many times a GPU's, and their \
             ratios differ from a GPU's (rasterization, atomics and memory traffic cost differently). Each stage is submitted \
             on its own and waited for before the next (`vsao::bench`), and its wall-clock time is \
             kept beside its timestamps. On this CPU adapter the wall-clock times are the headline figures (every table and \
             plot below but the timestamp tables): lavapipe's timestamps miss the tail of a render pass's deferred \
             rasterization, so the mask voxelizer (a render pass alone) times short while the parity voxelizer (whose resolve \
             pass waits for the rasterization) does not, and in some runs they put one stage's time into another's. On a GPU \
             the timestamps are the headline.\n"
        );
    }
}

/// What a run without a GPU could not measure.
pub fn footer(run: &mut Run) {
    if run.r.context().adapter_info.device_type != vsao::wgpu::DeviceType::Cpu {
        return;
    }
    let _ = writeln!(
        run.md,
        "## Not measured here\n\nGPU hardware: this run had no GPU, only lavapipe. A run of `cargo run --release -p \
         vsao-results` on a machine with a GPU (Vulkan, Metal or DX12) writes the same file with its numbers.\n"
    );
}
