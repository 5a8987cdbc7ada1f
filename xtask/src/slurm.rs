//! `cargo xtask slurm`: the sharded fit and the tiled reconstruction on a real one-node
//! SLURM cluster (`scripts/slurm.sh`), with the job scripts `btf slurm-script` writes,
//! compared byte for byte with the one-process runs; a task killed on its first attempt
//! is retried, and a task cancelled for good keeps the merge from running (and `btf
//! merge` then refuses the incomplete checkpoints).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail, ensure};

/// The fit of every run here: small enough for seconds per task.
const FIT: &[&str] = &[
    "fit",
    "--class",
    "leather",
    "--size",
    "12",
    "--sampling",
    "hemi2x6",
    "--components",
    "8,4,4",
    "--keep",
    "24",
    "--materials",
    "1-4",
];

/// How long any one wait for jobs may take.
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let mut release = false;
    let mut given: Option<PathBuf> = None;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--release" => release = true,
            // The test command passes the binary its workspace build just made: building
            // `-p btf-cli` alone resolves other features and profile, so it would compile
            // the whole tree a second time.
            "--btf" => given = Some(PathBuf::from(it.next().context("--btf needs a path")?)),
            _ => bail!("usage: cargo xtask slurm [--release | --btf PATH]"),
        }
    }
    let start = Instant::now();
    let btf = match given {
        Some(path) if release => bail!("--btf {} and --release exclude each other", path.display()),
        Some(path) => {
            let path = std::path::absolute(&path)?;
            if !path.is_file() {
                bail!("--btf {}: no such file", path.display());
            }
            path
        }
        None => {
            let mut build = vec!["build", "-p", "btf-cli"];
            if release {
                build.push("--release");
            }
            crate::cargo(root, &build)?;
            root.join("target").join(if release { "release" } else { "debug" }).join("btf")
        }
    };
    let cluster = root.join("scripts/slurm.sh");
    sh(&cluster, &["up"], root)?;
    let result = exercise(root, &btf);
    let down = sh(&cluster, &["down"], root);
    let summary = result?;
    down?;
    println!("{summary}slurm: all checks passed in {:.0} s", start.elapsed().as_secs_f64());
    Ok(())
}

fn exercise(root: &Path, btf: &Path) -> Result<String> {
    let conf = slurm_conf(root)?;
    let work = root.join("target/slurm-run");
    if work.exists() {
        std::fs::remove_dir_all(&work).with_context(|| format!("removing {}", work.display()))?;
    }
    std::fs::create_dir_all(&work)?;
    let ex = Exercise { btf, work, conf };
    let mut summary = ex.references()?;
    summary += &ex.sharded_fit()?;
    summary += &ex.cancelled_task()?;
    summary += &ex.tiled_reconstruction()?;
    Ok(summary)
}

/// The runs of [`exercise`]: each returns its summary lines.
struct Exercise<'a> {
    btf: &'a Path,
    /// The directory every run writes to.
    work: PathBuf,
    /// The cluster's `slurm.conf`.
    conf: PathBuf,
}

impl Exercise<'_> {
    /// `name` in the work directory.
    fn w(&self, name: &str) -> String {
        self.work.join(name).display().to_string()
    }

    fn run(&self, args: &[&str]) -> Result<()> {
        run_btf(self.btf, args)
    }

    /// The reconstruction of the one-process run and of the tiled one, without `-o`.
    fn reconstruct(&self) -> [String; 7] {
        [
            "reconstruct".into(),
            "--model".into(),
            self.w("whole.safetensors"),
            "--samples".into(),
            self.w("s.json"),
            "--measurements".into(),
            self.w("measured"),
        ]
    }

    /// Writes the job scripts of the sharded fit into `dir`, its tasks running `btf`, with
    /// the checkpoints in `checkpoints` and the model in `output`, and submits them:
    /// (array job, merge job).
    fn submit_fit(
        &self,
        dir: &str,
        btf: &str,
        checkpoints: &str,
        output: &str,
    ) -> Result<(String, String)> {
        let w = |name: &str| self.w(name);
        self.run(
            &[
                &["slurm-script", "--dir", &w(dir), "--cpus", "1", "--btf", btf, "--"][..],
                FIT,
                &["--checkpoints", &w(checkpoints), "-o", &w(output)],
            ]
            .concat(),
        )?;
        submit(&self.work.join(format!("{dir}/submit.sh")), &self.conf)
    }

    /// One process: the references.
    fn references(&self) -> Result<String> {
        let w = |name: &str| self.w(name);
        let t = Instant::now();
        self.run(&[FIT, &["-o", &w("whole.safetensors")]].concat())?;
        let test = w("leather12.bdi");
        self.run(&[
            "synth",
            "--class",
            "leather",
            "--index",
            "12",
            "--size",
            "12",
            "--sampling",
            "hemi2x6",
            "-o",
            &test,
        ])?;
        self.run(&[
            "sample",
            "--model",
            &w("whole.safetensors"),
            "--strategy",
            "random",
            "--budget",
            "12",
            "-o",
            &w("s.json"),
        ])?;
        self.run(&["measure", &test, "--samples", &w("s.json"), "-o", &w("measured")])?;
        let reconstruct = self.reconstruct();
        let reconstruct: Vec<&str> = reconstruct.iter().map(String::as_str).collect();
        self.run(&[&reconstruct[..], &["-o", &w("whole.btf")]].concat())?;
        Ok(format!(
            "one process: fit, measurement and reconstruction in {:.1} s\n",
            t.elapsed().as_secs_f64()
        ))
    }

    /// The sharded fit; the first attempt of task 1 is killed (SIGKILL, as the kernel's
    /// OOM killer would), so its retry is exercised.
    fn sharded_fit(&self) -> Result<String> {
        let (work, conf) = (&self.work, &self.conf);
        let flaky = wrapper(
            work,
            "btf-killed-once.sh",
            self.btf,
            "if [ \"${SLURM_ARRAY_TASK_ID:-}\" = 1 ] && [ ! -e \"$0.done\" ]; then : > \"$0.done\"; kill -9 $$; fi",
        )?;
        let t = Instant::now();
        let (array, merge) = self.submit_fit("fit", &flaky, "ckpt", "sharded.safetensors")?;
        let states = wait(conf, &[&array, &merge])?;
        ensure!(
            states.iter().all(|(_, s)| s == "COMPLETED"),
            "the sharded fit did not complete: {states:?}"
        );
        let task1 = std::fs::read_to_string(work.join(format!("fit/logs/btf-fit-{array}_1.out")))?;
        ensure!(
            task1.contains("attempt 1 of 2 failed with status 137"),
            "task 1's log does not show its killed first attempt:\n{task1}"
        );
        same_bytes(&work.join("sharded.safetensors"), &work.join("whole.safetensors"))?;
        Ok(format!(
            "sharded fit (4 tasks, task 1 killed once and retried, then the merge): {:.1} s, model byte-identical\n",
            t.elapsed().as_secs_f64()
        ))
    }

    /// A task cancelled for good: the merge must never run.
    fn cancelled_task(&self) -> Result<String> {
        let (w, work, conf) = (|name: &str| self.w(name), &self.work, &self.conf);
        let slow = wrapper(
            work,
            "btf-slow-task-2.sh",
            self.btf,
            "if [ \"${SLURM_ARRAY_TASK_ID:-}\" = 2 ]; then sleep 300; fi",
        )?;
        let (array, merge) =
            self.submit_fit("fit-cancelled", &slow, "ckpt-cancelled", "never.safetensors")?;
        let task2 = format!("{array}_2");
        wait_for_state(conf, &task2, "RUNNING")?;
        scontrol_like(conf, "scancel", &[&task2])?;
        let states = wait(conf, &[&array, &merge])?;
        let state_of = |id: &str| states.iter().find(|(i, _)| i == id).map(|(_, s)| s.as_str());
        ensure!(state_of(&task2) == Some("CANCELLED"), "task 2 was not cancelled: {states:?}");
        ensure!(state_of(&merge) == Some("CANCELLED"), "the merge was not cancelled: {states:?}");
        ensure!(!work.join("never.safetensors").exists(), "a model was written without task 2");
        let out = Command::new(self.btf)
            .args(["merge", &w("ckpt-cancelled"), "-o", &w("never.safetensors")])
            .output()?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        ensure!(
            !out.status.success() && stderr.contains("missing") && stderr.contains("2:log_y"),
            "btf merge accepted the checkpoints without task 2: {stderr}"
        );
        Ok("cancelled task 2: the merge job was cancelled by SLURM, `btf merge` refuses the checkpoints (material 2 missing)\n".into())
    }

    /// The tiled reconstruction.
    fn tiled_reconstruction(&self) -> Result<String> {
        let (w, work, conf) = (|name: &str| self.w(name), &self.work, &self.conf);
        let reconstruct = self.reconstruct();
        let reconstruct: Vec<&str> = reconstruct.iter().map(String::as_str).collect();
        let t = Instant::now();
        self.run(
            &[
                &["slurm-script", "--dir", &w("rec"), "--tiles", "4", "--cpus", "1", "--"][..],
                &reconstruct,
                &["-o", &w("tiled.btf")],
            ]
            .concat(),
        )?;
        let (array, assemble) = submit(&work.join("rec/submit.sh"), conf)?;
        let states = wait(conf, &[&array, &assemble])?;
        ensure!(
            states.iter().all(|(_, s)| s == "COMPLETED"),
            "the tiled reconstruction did not complete: {states:?}"
        );
        same_bytes(&work.join("tiled.btf"), &work.join("whole.btf"))?;
        Ok(format!(
            "tiled reconstruction (4 tasks, then the assembly): {:.1} s, BTF byte-identical\n",
            t.elapsed().as_secs_f64()
        ))
    }
}

/// A shell script that runs `prelude` and then `btf` with its arguments.
fn wrapper(work: &Path, name: &str, btf: &Path, prelude: &str) -> Result<String> {
    let path = work.join(name);
    let text = format!("#!/bin/sh\n{prelude}\nexec '{}' \"$@\"\n", btf.display());
    std::fs::write(&path, text)?;
    let mut perm = std::fs::metadata(&path)?.permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o755);
    std::fs::set_permissions(&path, perm)?;
    Ok(path.display().to_string())
}

fn run_btf(btf: &Path, args: &[&str]) -> Result<()> {
    let out = Command::new(btf)
        .args(args)
        .output()
        .with_context(|| format!("running {}", btf.display()))?;
    ensure!(
        out.status.success(),
        "btf {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(())
}

fn sh(script: &Path, args: &[&str], root: &Path) -> Result<()> {
    let status = Command::new("bash").arg(script).args(args).current_dir(root).status()?;
    ensure!(status.success(), "{} {} failed ({status})", script.display(), args.join(" "));
    Ok(())
}

/// The `SLURM_CONF` the cluster's clients need (`scripts/slurm.sh env`).
fn slurm_conf(root: &Path) -> Result<PathBuf> {
    let out = Command::new("bash").arg(root.join("scripts/slurm.sh")).arg("env").output()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let value = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("export SLURM_CONF="))
        .context("scripts/slurm.sh env printed no SLURM_CONF")?;
    Ok(PathBuf::from(value.trim_matches(|c| c == '"' || c == '\'')))
}

fn scontrol_like(conf: &Path, tool: &str, args: &[&str]) -> Result<String> {
    let out = Command::new(tool).args(args).env("SLURM_CONF", conf).output()?;
    ensure!(
        out.status.success(),
        "{tool} {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs a `submit.sh` and returns the array's and the final step's job ids.
fn submit(script: &Path, conf: &Path) -> Result<(String, String)> {
    let out = Command::new("sh").arg(script).env("SLURM_CONF", conf).output()?;
    ensure!(out.status.success(), "{}: {}", script.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let mut ids = text.split_whitespace().map(str::to_string);
    match (ids.next(), ids.next()) {
        (Some(a), Some(b)) => Ok((a, b)),
        _ => bail!("{} printed no job ids: {text}", script.display()),
    }
}

/// `(id, state)` of each job and array task of `ids` (`<array>_<task>` for tasks).
fn states(conf: &Path, ids: &[&str]) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    for id in ids {
        let text = scontrol_like(conf, "scontrol", &["-o", "show", "job", id])?;
        for line in text.lines() {
            let field = |key: &str| {
                line.split_whitespace().find_map(|f| f.strip_prefix(key)).map(str::to_string)
            };
            let state = field("JobState=").context("a job without JobState")?;
            let name = match (field("ArrayJobId="), field("ArrayTaskId=")) {
                (Some(a), Some(t)) => format!("{a}_{t}"),
                _ => id.to_string(),
            };
            out.push((name, state));
        }
    }
    Ok(out)
}

/// Waits until no job or task of `ids` is pending or running; returns their states.
fn wait(conf: &Path, ids: &[&str]) -> Result<Vec<(String, String)>> {
    let start = Instant::now();
    loop {
        let now = states(conf, ids)?;
        let busy = now.iter().any(|(_, s)| {
            matches!(
                s.as_str(),
                "PENDING"
                    | "RUNNING"
                    | "CONFIGURING"
                    | "COMPLETING"
                    | "REQUEUED"
                    | "RESIZING"
                    | "SUSPENDED"
            )
        });
        if !busy {
            return Ok(now);
        }
        ensure!(
            start.elapsed() < JOB_TIMEOUT,
            "jobs {ids:?} still busy after {JOB_TIMEOUT:?}: {now:?}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn wait_for_state(conf: &Path, id: &str, want: &str) -> Result<()> {
    let start = Instant::now();
    loop {
        if states(conf, &[id])?.iter().any(|(_, s)| s == want) {
            return Ok(());
        }
        ensure!(start.elapsed() < JOB_TIMEOUT, "{id} never reached {want}");
        std::thread::sleep(Duration::from_millis(300));
    }
}

fn same_bytes(a: &Path, b: &Path) -> Result<()> {
    let (x, y) = (std::fs::read(a)?, std::fs::read(b)?);
    ensure!(
        x == y,
        "{} and {} differ ({} and {} bytes)",
        a.display(),
        b.display(),
        x.len(),
        y.len()
    );
    Ok(())
}
