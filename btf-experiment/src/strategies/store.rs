//! The store folder of a comparison: the model, the held-out material and each finished
//! row, with what made them, so a rerun reuses exactly what it would compute again.
//!
//! Layout: `inputs.json` (what the model and the held-out material were made from,
//! written last), `model.safetensors` (btf-model's model file), `held-out.btf` (DFMF, as
//! `btf synth` writes it), `rows/<strategy>-<budget>.json` (the row and its key). Every
//! file is written atomically; a file made from anything else is recomputed and replaced.

use std::io::Read;
use std::path::{Path, PathBuf};

use btf_core::Btf;
use btf_io::{Format, ReadOptions, WriteOptions};
use btf_model::{ClusterModel, ModelKind};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::{StrategiesParams, StrategyRow};
use crate::{Error, Result};

/// Version of the stored files' meaning: files of another version are recomputed.
const STORE_VERSION: u32 = 1;

/// What the model and the held-out material are made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Inputs {
    version: u32,
    class: String,
    size: usize,
    sampling: String,
    kind: ModelKind,
    components: [usize; 3],
    keep: usize,
}

impl Inputs {
    pub(super) fn of(params: &StrategiesParams) -> Self {
        Inputs {
            version: STORE_VERSION,
            class: params.class.id().to_string(),
            size: params.size,
            sampling: params.sampling.clone(),
            kind: params.kind,
            components: params.components,
            keep: params.keep,
        }
    }
}

/// What one row is made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct RowKey {
    pub(super) inputs: Inputs,
    pub(super) strategy: String,
    pub(super) budget: usize,
    pub(super) steps: usize,
    pub(super) patience: Option<usize>,
    pub(super) seed: u64,
    pub(super) guard: bool,
}

#[derive(Serialize, Deserialize)]
struct StoredRow {
    key: RowKey,
    row: StrategyRow,
}

/// A comparison's store folder.
pub(super) struct Store {
    dir: PathBuf,
}

fn json_error(path: &Path, e: serde_json::Error) -> Error {
    Error::invalid_parameter("strategy store", format!("{}: {e}", path.display()))
}

impl Store {
    /// The store in `dir`, created if need be.
    pub(super) fn open(dir: &Path) -> Result<Store> {
        let rows = dir.join("rows");
        std::fs::create_dir_all(&rows).map_err(|e| btf_core::Error::io(&rows, e))?;
        Ok(Store { dir: dir.to_path_buf() })
    }

    fn inputs_path(&self) -> PathBuf {
        self.dir.join("inputs.json")
    }

    fn model_path(&self) -> PathBuf {
        self.dir.join("model.safetensors")
    }

    fn held_out_path(&self) -> PathBuf {
        self.dir.join("held-out.btf")
    }

    fn row_path(&self, strategy: &str, budget: usize) -> PathBuf {
        self.dir.join("rows").join(format!("{strategy}-{budget}.json"))
    }

    /// The stored model and held-out material, if they were made from `inputs` and read
    /// back whole; `None` (with a log line saying why) otherwise.
    pub(super) fn inputs(&self, inputs: &Inputs) -> Option<(ClusterModel, Btf)> {
        let path = self.inputs_path();
        match read_json::<Inputs>(&path) {
            None => return None,
            Some(stored) if stored != *inputs => {
                log::warn!("{}: made from other parameters, fitting anew", path.display());
                return None;
            }
            Some(_) => {}
        }
        let model = ClusterModel::load(&self.model_path())
            .map_err(|e| log::warn!("{e}: fitting anew"))
            .ok()?;
        let held_out = btf_io::read(&self.held_out_path(), &ReadOptions::default())
            .map_err(|e| log::warn!("{e}: generating anew"))
            .ok()?;
        log::info!("reusing the model and the held-out material in {}", self.dir.display());
        Some((model, held_out))
    }

    /// Stores the model and the held-out material made from `inputs`; returns the
    /// held-out material as stored (DFMF keeps f16 planes), which every row is evaluated
    /// on, so a rerun that reads it back measures the same material.
    pub(super) fn save_inputs(
        &self,
        inputs: &Inputs,
        model: &ClusterModel,
        held_out: &Btf,
    ) -> Result<Btf> {
        // inputs.json goes first and last: removed, nothing stored counts until both
        // files are written.
        let marker = self.inputs_path();
        if let Err(e) = std::fs::remove_file(&marker)
            && e.kind() != std::io::ErrorKind::NotFound
        {
            return Err(btf_core::Error::io(&marker, e).into());
        }
        model.save(&self.model_path())?;
        let path = self.held_out_path();
        btf_io::write(&path, held_out, &WriteOptions::new(Format::Dfmf))?;
        let stored = btf_io::read(&path, &ReadOptions::default())?;
        write_json(&marker, inputs)?;
        Ok(stored)
    }

    /// The stored row of `key`, if there is one made from exactly that.
    pub(super) fn row(&self, key: &RowKey) -> Option<StrategyRow> {
        let path = self.row_path(&key.strategy, key.budget);
        let stored = read_json::<StoredRow>(&path)?;
        if stored.key != *key {
            log::info!("{}: made from other parameters, running it anew", path.display());
            return None;
        }
        Some(stored.row)
    }

    /// Stores `row` under `key`.
    pub(super) fn save_row(&self, key: &RowKey, row: &StrategyRow) -> Result<()> {
        let stored = StoredRow { key: key.clone(), row: row.clone() };
        write_json(&self.row_path(&key.strategy, key.budget), &stored)
    }
}

/// A stored JSON file's value; `None` if it is missing, and (with a warning) if it does
/// not parse as `T`.
fn read_json<T: DeserializeOwned>(path: &Path) -> Option<T> {
    let mut text = String::new();
    btf_core::open_input(path).ok()?.read_to_string(&mut text).ok()?;
    serde_json::from_str(&text)
        .map_err(|e| log::warn!("{}: {e}; recomputing it", path.display()))
        .ok()
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| json_error(path, e))? + "\n";
    Ok(btf_core::write_atomic(path, text.as_bytes())?)
}
