//! `btf slurm-script`: the scripts it writes, run task by task with `sh` the way SLURM
//! runs them (`SLURM_ARRAY_TASK_ID` set, from another folder), give the one-process
//! results byte for byte, and each task's peak memory stays under its `--mem`.
//! (`cargo xtask slurm` runs the same scripts on a real SLURM cluster.)

mod common;
use common::{btf, ok};

use std::path::Path;
use std::process::Command;

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// Runs a generated sbatch file as SLURM would (with `task` as the array task id, in
/// another working folder), checks it succeeded, and returns its peak memory in MiB as
/// btf logged it and the script's `--mem` in MiB.
fn run_script(script: &Path, task: Option<usize>, cwd: &Path) -> (u64, u64) {
    let mut cmd = Command::new("sh");
    cmd.arg(script).current_dir(cwd).env("SLURM_CPUS_PER_TASK", "1");
    if let Some(t) = task {
        cmd.env("SLURM_ARRAY_TASK_ID", t.to_string());
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{} task {task:?}: {stderr}", script.display());
    let peak = stderr
        .lines()
        .find_map(|l| l.split("peak memory ").nth(1))
        .and_then(|r| r.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| panic!("no peak memory line in {stderr}"));
    let text = std::fs::read_to_string(script).unwrap();
    let mem = text
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --mem="))
        .and_then(|m| m.strip_suffix('M')?.parse().ok())
        .expect("a --mem line");
    (peak, mem)
}

#[test]
fn scripts_reproduce_the_one_process_results() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let elsewhere = d.join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let fit_args = [
        "fit",
        "--class",
        "leather",
        "--size",
        "9",
        "--sampling",
        "hemi2x6",
        "--components",
        "8,4,4",
        "--keep",
        "24",
        "--materials",
        "1-3",
    ];

    // The sharded fit: three tasks, then the merge, against `btf fit` in one process.
    let whole_model = p(d, "whole.safetensors");
    let mut args = fit_args.to_vec();
    args.extend(["-o", &whole_model]);
    ok(&args);
    let jobs = d.join("fit-jobs");
    let (ckpt, model) = (p(d, "ckpt"), p(d, "sharded.safetensors"));
    let mut args = vec!["slurm-script", "--dir", jobs.to_str().unwrap(), "--cpus", "1", "--"];
    args.extend(fit_args);
    args.extend(["--checkpoints", &ckpt, "-o", &model]);
    let text = ok(&args);
    assert!(text.contains("fit-material.sbatch (3 tasks, --mem"), "{text}");
    let sbatch = std::fs::read_to_string(jobs.join("fit-material.sbatch")).unwrap();
    assert!(
        sbatch.contains("#SBATCH --array=0-2")
            && sbatch.contains("--material \"$SLURM_ARRAY_TASK_ID\""),
        "{sbatch}"
    );
    let submit = std::fs::read_to_string(jobs.join("submit.sh")).unwrap();
    assert!(
        submit.contains("--dependency=afterok:") && submit.contains("merge.sbatch"),
        "{submit}"
    );
    for task in 0..3 {
        let (peak, mem) = run_script(&jobs.join("fit-material.sbatch"), Some(task), &elsewhere);
        assert!(peak < mem, "fit task {task}: peak {peak} MiB, --mem {mem} MiB");
    }
    let (peak, mem) = run_script(&jobs.join("merge.sbatch"), None, &elsewhere);
    assert!(peak < mem, "merge: peak {peak} MiB, --mem {mem} MiB");
    assert!(
        std::fs::read(&model).unwrap() == std::fs::read(&whole_model).unwrap(),
        "sharded model differs"
    );

    // The tiled reconstruction: four bands, then the assembly.
    let test = p(d, "leather12.bdi");
    ok(&[
        "synth",
        "--class",
        "leather",
        "--index",
        "12",
        "--size",
        "9",
        "--sampling",
        "hemi2x6",
        "-o",
        &test,
    ]);
    let samples = p(d, "s.json");
    ok(&["sample", "--model", &model, "--strategy", "random", "--budget", "12", "-o", &samples]);
    let meas = p(d, "meas");
    ok(&["measure", &test, "--samples", &samples, "-o", &meas]);
    let whole = p(d, "whole.btf");
    let rec = ["reconstruct", "--model", &model, "--samples", &samples, "--measurements", &meas];
    let mut args = rec.to_vec();
    args.extend(["-o", &whole]);
    ok(&args);
    let jobs = d.join("rec-jobs");
    let tiled = p(d, "tiled.btf");
    let mut args =
        vec!["slurm-script", "--dir", jobs.to_str().unwrap(), "--tiles", "4", "--cpus", "1", "--"];
    args.extend(rec);
    args.extend(["-o", &tiled]);
    let text = ok(&args);
    assert!(text.contains("reconstruct-tile.sbatch (4 tasks, --mem"), "{text}");
    for task in 0..4 {
        let (peak, mem) = run_script(&jobs.join("reconstruct-tile.sbatch"), Some(task), &elsewhere);
        assert!(peak < mem, "tile {task}: peak {peak} MiB, --mem {mem} MiB");
    }
    let (peak, mem) = run_script(&jobs.join("assemble.sbatch"), None, &elsewhere);
    assert!(peak < mem, "assemble: peak {peak} MiB, --mem {mem} MiB");
    assert!(
        std::fs::read(&tiled).unwrap() == std::fs::read(&whole).unwrap(),
        "assembled file differs"
    );

    // What cannot be split is refused with the reason.
    for (args, want) in [
        (
            vec![
                "slurm-script",
                "--dir",
                "x",
                "--",
                "fit",
                "--class",
                "leather",
                "-o",
                "m.safetensors",
            ],
            "needs --checkpoints",
        ),
        (
            vec![
                "slurm-script",
                "--dir",
                "x",
                "--",
                "reconstruct",
                "--model",
                &model,
                "--samples",
                &samples,
                "--measurements",
                &meas,
                "-o",
                "r.btf",
            ],
            "--tiles N",
        ),
        (
            vec![
                "slurm-script",
                "--dir",
                "x",
                "--tiles",
                "10",
                "--",
                "reconstruct",
                "--model",
                &model,
                "--samples",
                &samples,
                "--measurements",
                &meas,
                "-o",
                "r.btf",
            ],
            "the texture has 9 rows",
        ),
        (
            vec!["slurm-script", "--dir", "x", "--", "info", "a.btf"],
            "not a valid `btf fit` or `btf reconstruct`",
        ),
    ] {
        let out = btf(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    }
}
