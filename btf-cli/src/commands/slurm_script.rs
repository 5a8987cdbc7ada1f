//! `btf slurm-script --dir DIR [--tiles N] -- fit …|reconstruct …`: the SLURM batch
//! scripts that run a `btf fit` as a sharded job array plus its merge, or a `btf
//! reconstruct` as a tiled job array plus its assembly, with each task's memory estimated
//! from the problem's matrix sizes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use btf_io::{Limits, Sampling};
use btf_model::{ModelInfo, ModelKind};
use clap::Parser;

use super::{emit, emit_json, fit, reconstruct};

/// Write SLURM batch scripts for a sharded fit or a tiled reconstruction.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf slurm-script --dir jobs/gravel --cpus 8 -- \\\n      \
    fit --class gravel --size 128 --sampling dome151 --checkpoints ckpt/ -o gravel.safetensors\n  \
    btf slurm-script --dir jobs/rec --tiles 16 -- \\\n      \
    reconstruct --model gravel.safetensors --samples s.json --measurements measured/ -o rec.btf\n  \
    jobs/gravel/submit.sh      (submits the array, then the final step after it)\n\n\
    The command after -- is the one-process command, as it would be run; it is checked\n\
    here. Fit: one task per training material (`btf fit-material … --material I`), then\n\
    `btf merge`. Reconstruct: one task per band of texel rows (`--tile I --tiles N` into\n\
    DIR/tiles/), then `btf assemble`. Every path is made absolute, so the scripts run from\n\
    any folder. A task whose attempt fails or is killed runs it again (--attempts); the\n\
    final step starts only once every task has succeeded (afterok; cancelled if one fails\n\
    for good). --mem of each script is estimated from the matrix sizes (printed per step).")]
pub struct Args {
    /// Folder for the scripts (created if missing; scripts there are replaced), their logs
    /// (DIR/logs) and a reconstruction's tiles (DIR/tiles).
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
    /// Reconstruction: bands of texel rows, one task each.
    #[arg(long, value_name = "N")]
    pub tiles: Option<usize>,
    /// CPUs per task (the btf thread count of each task).
    #[arg(long, default_value_t = 4)]
    pub cpus: usize,
    /// Wall-time limit of each task, in SLURM's --time format.
    #[arg(long, default_value = "1-00:00:00")]
    pub time: String,
    /// Partition (default: the cluster's default partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Attempts per task before it counts as failed.
    #[arg(long, default_value_t = 2)]
    pub attempts: usize,
    /// The btf binary the tasks run (default: this one, by its absolute path).
    #[arg(long, value_name = "PATH")]
    pub btf: Option<PathBuf>,
    /// Print what was written as JSON.
    #[arg(long)]
    pub json: bool,
    /// The one-process command: `fit …` or `reconstruct …`.
    #[arg(last = true, required = true, value_name = "COMMAND")]
    pub command: Vec<String>,
}

/// The commands that can be split.
#[derive(Debug, Parser)]
#[command(no_binary_name = true)]
enum Split {
    Fit(fit::Args),
    Reconstruct(reconstruct::Args),
}

/// Memory of the program itself (binary, thread stacks, allocator slack) on top of the
/// matrices (a small run peaks at 15 MiB), and the factor of headroom over the estimate.
const BASE_BYTES: u64 = 128 << 20;
const HEADROOM: f64 = 1.25;

/// One job script: its file name, SLURM name, array size (if an array), memory, command.
struct Step {
    file: &'static str,
    name: String,
    array: Option<usize>,
    mem_bytes: u64,
    command: String,
    /// Why the memory is what it is, for the user.
    memory_note: String,
}

/// Runs `btf slurm-script`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.cpus == 0 || args.attempts == 0 {
        bail!("--cpus and --attempts must be at least 1");
    }
    let split = Split::try_parse_from(&args.command).map_err(|e| {
        anyhow::anyhow!("the command after -- is not a valid `btf fit` or `btf reconstruct`: {e}")
    })?;
    let btf = match &args.btf {
        Some(p) => p.clone(),
        None => std::env::current_exe().context("locating this btf binary")?,
    };
    let dir = absolute(&args.dir)?;
    let (array, last) = match split {
        Split::Fit(fit) => {
            if args.tiles.is_some() {
                bail!("--tiles splits a reconstruction; a fit is split by material");
            }
            fit_steps(&fit)?
        }
        Split::Reconstruct(rec) => {
            let Some(tiles) = args.tiles else {
                bail!("say into how many bands of rows to split the reconstruction: --tiles N");
            };
            reconstruct_steps(&rec, tiles, &dir)?
        }
    };
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("creating {}", dir.join("logs").display()))?;
    let mut written = Vec::new();
    for step in [&array, &last] {
        let path = dir.join(step.file);
        btf_io::write_atomic(&path, script(step, &args, &btf, &dir).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        make_executable(&path)?;
        written.push(path);
    }
    let submit = dir.join("submit.sh");
    btf_io::write_atomic(&submit, submit_script(&array, &last).as_bytes())
        .with_context(|| format!("writing {}", submit.display()))?;
    make_executable(&submit)?;

    if args.json {
        let step_json = |s: &Step, path: &Path| {
            serde_json::json!({
                "script": path.display().to_string(),
                "name": s.name,
                "tasks": s.array,
                "mem_mib": s.mem_bytes >> 20,
                "memory": s.memory_note,
            })
        };
        return emit_json(&serde_json::json!({
            "output": dir.display().to_string(),
            "submit": submit.display().to_string(),
            "array": step_json(&array, &written[0]),
            "final": step_json(&last, &written[1]),
        }));
    }
    let mut text = String::new();
    for (s, path) in [&array, &last].iter().zip(&written) {
        let tasks = s.array.map_or_else(|| "1 job".to_string(), |n| format!("{n} tasks"));
        let _ = writeln!(
            text,
            "wrote {} ({tasks}, --mem {} MiB: {})",
            path.display(),
            s.mem_bytes >> 20,
            s.memory_note
        );
    }
    let _ = writeln!(text, "wrote {}: run it to submit both", submit.display());
    emit(&text)
}

/// The fit-material array and the merge.
fn fit_steps(a: &fit::Args) -> anyhow::Result<(Step, Step)> {
    if a.material.is_some() || a.merge.is_some() {
        bail!("give the one-process `btf fit` (no --material, no --merge); the scripts add them");
    }
    let Some(checkpoints) = &a.checkpoints else {
        bail!("a sharded fit needs --checkpoints DIR, a folder every task can write");
    };
    let Some(output) = &a.output else { bail!("say where the model goes: -o MODEL") };
    super::check_extension(output, "a safetensors model", &["safetensors"])?;
    let params = fit::params(&a.fit, a.checkpoints.as_deref())?;
    let source = fit::source(&a.fit)?;
    let materials = source.len();
    if materials == 0 {
        bail!("the selection holds no materials");
    }
    // The largest material sizes the tasks (files may differ in size).
    let (texels, lights, views) = if a.fit.from.is_empty() {
        let s = Sampling::by_name(&a.fit.sampling).context("unknown sampling")?;
        (a.fit.size * a.fit.size, s.len(), s.len())
    } else {
        let mut most = (0, 0, 0);
        for path in fit::input_files(&a.fit.from)? {
            let info = btf_io::inspect_any(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            let texels = a.fit.crop.map_or(info.width * info.height, |c| c.width * c.height);
            let t = (texels, info.lights.len(), info.views.len());
            if t.0 * t.1 * t.2 > most.0 * most.1 * most.2 {
                most = t;
            }
        }
        most
    };
    let n = (lights * views) as u64;
    let p2 = params.kind.texels_per_column() as u64;
    let rows = p2 * n;
    // A material gives at most as many components as its matrix has columns (its texels,
    // or its non-overlapping patches).
    let columns = texels as u64 / p2;
    let k = (*params.components.iter().max().expect("three channels") as u64).min(columns);
    let sketch =
        (k + btf_model::RandomizedSvdParams::default().oversample as u64).min(columns.max(1));
    let material = 12 * texels as u64 * n; // three f32 channels
    // The material, one channel's data matrix (a copy for ABTF patches), the randomized
    // SVD's sketch and orthonormalisation (f32 and f64 copies, 24 bytes per entry) and the
    // checkpoint's basis.
    let channel = if matches!(params.kind, ModelKind::Abtf { .. }) { material / 3 } else { 0 };
    let fit_bytes = material + channel + 24 * rows * sketch + 4 * rows * k;
    // The merge: two bases of up to `keep` columns (fewer when the materials give fewer)
    // side by side, in f32 and as an f64 copy orthonormalised in place (16 bytes per
    // entry), and the two inputs.
    let keep = (params.keep as u64).min(materials as u64 * k);
    let merge_bytes = 16 * rows * 2 * keep + 8 * rows * keep;
    let mut fit_cmd = fit_arguments(a, checkpoints)?;
    fit_cmd.push("--material".into());
    let material_arg = "\"$SLURM_ARRAY_TASK_ID\"".to_string();
    let mut merge_cmd = vec!["merge".to_string(), quote_path(&absolute(checkpoints)?)];
    if let Some(keep) = a.fit.keep {
        merge_cmd.extend(["--keep".into(), keep.to_string()]);
    }
    merge_cmd.extend(["-o".into(), quote_path(&absolute(output)?)]);
    Ok((
        Step {
            file: "fit-material.sbatch",
            name: "btf-fit".into(),
            array: Some(materials),
            mem_bytes: with_headroom(fit_bytes),
            command: format!("fit-material {} {material_arg}", fit_cmd.join(" ")),
            memory_note: format!(
                "a {texels}-texel material at {lights}×{views} directions and a {rows}×{sketch} sketch"
            ),
        },
        Step {
            file: "merge.sbatch",
            name: "btf-merge".into(),
            array: None,
            mem_bytes: with_headroom(merge_bytes),
            command: merge_cmd.join(" "),
            memory_note: format!("two {rows}×{keep} bases merged"),
        },
    ))
}

/// The arguments of `btf fit` for one task, paths absolute (without --material).
fn fit_arguments(a: &fit::Args, checkpoints: &Path) -> anyhow::Result<Vec<String>> {
    let mut v = Vec::new();
    if let Some(class) = &a.fit.class {
        v.extend(["--class".into(), quote(class)]);
        v.extend([
            "--size".into(),
            a.fit.size.to_string(),
            "--sampling".into(),
            quote(&a.fit.sampling),
        ]);
        let members: Vec<String> = a.fit.materials.0.iter().map(usize::to_string).collect();
        v.extend(["--materials".into(), members.join(",")]);
    } else {
        v.push("--from".into());
        for f in fit::input_files(&a.fit.from)? {
            v.push(quote_path(&absolute(&f)?));
        }
        if let Some(c) = a.fit.crop {
            v.extend(["--crop".into(), format!("{},{},{},{}", c.x, c.y, c.width, c.height)]);
        }
    }
    v.extend(["--kind".into(), quote(&a.fit.kind), "--patch".into(), a.fit.patch.to_string()]);
    let [ky, ku, kv] = a.fit.components.0;
    v.extend(["--components".into(), format!("{ky},{ku},{kv}")]);
    if let Some(keep) = a.fit.keep {
        v.extend(["--keep".into(), keep.to_string()]);
    }
    v.extend(["--fitter".into(), quote(&a.fit.fitter), "--seed".into(), a.fit.seed.to_string()]);
    if a.fit.mean {
        v.push("--mean".into());
    }
    v.extend(["--checkpoints".into(), quote_path(&absolute(checkpoints)?)]);
    if a.refit_stale {
        v.push("--refit-stale".into());
    }
    Ok(v)
}

/// The tile array and the assembly.
fn reconstruct_steps(
    a: &reconstruct::Args,
    tiles: usize,
    dir: &Path,
) -> anyhow::Result<(Step, Step)> {
    if a.tile.is_some() || a.tiles.is_some() {
        bail!("give the one-process `btf reconstruct` (no --tile); --tiles N goes before --");
    }
    let format = reconstruct::output_format(a.format.as_deref(), &a.output)?;
    let models: Vec<PathBuf> = match (&a.model, &a.models) {
        (Some(m), _) => vec![m.clone()],
        (None, Some(d)) => reconstruct::model_files(d)?,
        (None, None) => bail!("--model or --models is required"),
    };
    let mut largest: Option<ModelInfo> = None;
    for m in &models {
        let info = ModelInfo::read(m).with_context(|| format!("reading {}", m.display()))?;
        let size = |i: &ModelInfo| i.rows() * i.components.iter().sum::<usize>();
        if largest.as_ref().is_none_or(|l| size(&info) > size(l)) {
            largest = Some(info);
        }
    }
    let Some(model) = largest else { bail!("no model files (*.safetensors) to reconstruct with") };
    let manifest = btf_io::read_manifest(&a.measurements, &Limits::default())
        .with_context(|| format!("reading the measurements in {}", a.measurements.display()))?;
    let (w, h) = (manifest.width as u64, manifest.height as u64);
    if tiles == 0 || tiles as u64 > h {
        bail!("--tiles {tiles}: the texture has {h} rows, so 1 to {h} tiles");
    }
    let ns = manifest.entries.len() as u64;
    let n = (model.lights.len() * model.views.len()) as u64;
    let p = model.kind.patch() as u64;
    let rows = model.rows() as u64;
    let k_sum: u64 = model.components.iter().map(|&k| k as u64).sum();
    let k_max = *model.components.iter().max().expect("three channels") as u64;
    let band = h.div_ceil(tiles as u64);
    let measured_rows = p * p * ns;
    // Model bases (f32), the measurement in RGB and colour model 11, one channel's
    // operator: MU, its SVD and the operator in f64, the f32 operator; the band's output,
    // the crop around it for one channel, the patch batches. The crop is widened to whole
    // batches of rows of patch positions, at most 2(r − 1) rows more for batches of r
    // rows, which take less than two batches' memory.
    let tile_bytes = 4 * rows * k_sum
        + 2 * 12 * w * h * ns
        + 8 * measured_rows * k_max * 3
        + 8 * k_max * k_max
        + 4 * measured_rows * k_max
        + 12 * band * w * n
        + 4 * (band + 2 * (p - 1)) * w * n
        + 3 * btf_recon::DEFAULT_BATCH_BYTES as u64;
    // The whole texture, and the writer's work on it: the DFMF writer's colour-model copy
    // and factorisation took 4 times the texture at 24×24 texels on ubo81 (238 MiB peak).
    let whole = 12 * w * h * n;
    let assemble_bytes = 5 * whole;
    let stem =
        a.output.file_stem().map_or_else(|| "rec".into(), |s| s.to_string_lossy().into_owned());
    let tile_dir = dir.join("tiles");
    let tile_path = |i: &str| quote_path(&tile_dir.join(format!("{stem}-{i}.tile")));
    let mut rec = vec!["reconstruct".to_string()];
    match (&a.model, &a.models) {
        (Some(m), _) => rec.extend(["--model".into(), quote_path(&absolute(m)?)]),
        (None, Some(d)) => rec.extend(["--models".into(), quote_path(&absolute(d)?)]),
        (None, None) => unreachable!("checked above"),
    }
    rec.extend(["--samples".into(), quote_path(&absolute(&a.samples)?)]);
    rec.extend(["--measurements".into(), quote_path(&absolute(&a.measurements)?)]);
    match a.ridge {
        Some(reconstruct::Ridge::Auto) => rec.extend(["--ridge".into(), "auto".into()]),
        Some(reconstruct::Ridge::Fixed(l)) => rec.extend(["--ridge".into(), l.to_string()]),
        None => {}
    }
    rec.extend([
        "--tolerance".into(),
        a.tolerance.to_string(),
        "--seed".into(),
        a.seed.to_string(),
    ]);
    if a.raw {
        rec.push("--raw".into());
    }
    rec.extend([
        "--tile".into(),
        "\"$SLURM_ARRAY_TASK_ID\"".into(),
        "--tiles".into(),
        tiles.to_string(),
        "-o".into(),
        format!("{}\"$SLURM_ARRAY_TASK_ID\".tile", quote_path(&tile_dir.join(format!("{stem}-")))),
    ]);
    let mut asm = vec!["assemble".to_string()];
    asm.extend((0..tiles).map(|i| tile_path(&i.to_string())));
    asm.extend(["--format".into(), format.name().into()]);
    if let Some(k) = a.components {
        asm.extend(["--components".into(), k.to_string()]);
    }
    asm.extend(["-o".into(), quote_path(&absolute(&a.output)?)]);
    std::fs::create_dir_all(&tile_dir)
        .with_context(|| format!("creating {}", tile_dir.display()))?;
    Ok((
        Step {
            file: "reconstruct-tile.sbatch",
            name: "btf-reconstruct".into(),
            array: Some(tiles),
            mem_bytes: with_headroom(tile_bytes),
            command: rec.join(" "),
            memory_note: format!(
                "{rows}×{k_sum} bases, {ns} images of {w}×{h}, a {measured_rows}×{k_max} operator, bands of {band} rows"
            ),
        },
        Step {
            file: "assemble.sbatch",
            name: "btf-assemble".into(),
            array: None,
            mem_bytes: with_headroom(assemble_bytes),
            command: asm.join(" "),
            memory_note: format!("the {w}×{h} texture at {n} pairs and the writer's factorisation"),
        },
    ))
}

fn with_headroom(bytes: u64) -> u64 {
    ((bytes + BASE_BYTES) as f64 * HEADROOM) as u64
}

/// The sbatch file of one step.
fn script(step: &Step, args: &Args, btf: &Path, dir: &Path) -> String {
    let mut s = String::from("#!/bin/sh\n");
    let _ = writeln!(s, "#SBATCH --job-name={}", step.name);
    let log = match step.array {
        Some(n) => {
            let _ = writeln!(s, "#SBATCH --array=0-{}", n - 1);
            "%x-%A_%a.out"
        }
        None => "%x-%j.out",
    };
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", args.cpus);
    let _ = writeln!(s, "#SBATCH --mem={}M", step.mem_bytes >> 20);
    let _ = writeln!(s, "#SBATCH --time={}", args.time);
    let _ = writeln!(s, "#SBATCH --output={}", dir.join("logs").join(log).display());
    if let Some(p) = &args.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    let _ = writeln!(s, "# Written by `btf slurm-script`; --mem: {}.", step.memory_note);
    let _ = writeln!(
        s,
        "# A failed or killed attempt is run again, up to {} attempts: the step is idempotent\n\
         # (a fit resumes from its checkpoints, a tile or output is replaced atomically).",
        args.attempts
    );
    s.push_str("set -u\nstatus=1\n");
    let _ = writeln!(s, "for attempt in $(seq {}); do", args.attempts);
    let _ = writeln!(
        s,
        "    {} -v --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" {} && exit 0",
        quote_path(btf),
        step.command
    );
    s.push_str("    status=$?\n");
    let _ = writeln!(
        s,
        "    echo \"btf-slurm: attempt $attempt of {} failed with status $status\" >&2",
        args.attempts
    );
    s.push_str("done\nexit \"$status\"\n");
    s
}

/// Submits the array, then the final step to run only once every task has succeeded.
fn submit_script(array: &Step, last: &Step) -> String {
    format!(
        "#!/bin/sh\n\
         # Written by `btf slurm-script`: submits {array} as a job array, then {last}, which\n\
         # runs once every task has succeeded (and is cancelled if one fails for good).\n\
         # Prints the two job ids.\n\
         set -eu\n\
         here=$(cd \"$(dirname \"$0\")\" && pwd)\n\
         array=$(sbatch --parsable \"$here/{array}\")\n\
         array=${{array%%;*}}\n\
         last=$(sbatch --parsable --dependency=afterok:\"$array\" --kill-on-invalid-dep=yes \"$here/{last}\")\n\
         echo \"$array ${{last%%;*}}\"\n",
        array = array.file,
        last = last.file
    )
}

fn absolute(path: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(path).with_context(|| format!("making {} absolute", path.display()))
}

/// A shell word for `s`, single-quoted where needed.
fn quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./,:=+".contains(c)) {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn quote_path(p: &Path) -> String {
    quote(&p.display().to_string())
}

#[cfg(unix)]
fn make_executable(path: &Path) -> anyhow::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
        .with_context(|| format!("making {} executable", path.display()))
}

#[cfg(not(unix))]
fn make_executable(_: &Path) -> anyhow::Result<()> {
    Ok(())
}
