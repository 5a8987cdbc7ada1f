//! `btf view FILE [FILE2] [--port N] [--open]`: the interactive viewer in a web browser.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;

use crate::view::{Served, Viewer, bind};

/// Serve a viewer page on 127.0.0.1: the material live on a shape (WebGL2), with light
/// and view widgets, and a second file side by side, A/B or as a difference.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf view material.btf\n  \
    btf view truth.bdi reconstruction.btf --port 8123 --open\n\n\
    Only the named files are served, on 127.0.0.1; the page is built into the binary.\n\
    The GPU decodes each file from a per-channel factorisation (the page asks for the\n\
    number of components, 16 by default, and a crop for large files) and interpolates\n\
    between the sampled directions as `btf render` does. Ctrl-C stops the server.")]
pub struct Args {
    /// The file to view.
    pub file: PathBuf,
    /// A second file to compare with (e.g. a reconstruction of the first).
    pub file2: Option<PathBuf>,
    /// Port on 127.0.0.1 (default: a free one).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub port: u16,
    /// Open the page in the desktop's browser (xdg-open).
    #[arg(long)]
    pub open: bool,
}

/// Runs `btf view`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut files = Vec::new();
    for path in std::iter::once(args.file).chain(args.file2) {
        let info =
            btf_io::inspect_any(&path).with_context(|| format!("reading {}", path.display()))?;
        files.push(Served { path, info });
    }
    let listener = bind(args.port)?;
    let url = format!("http://{}/", listener.local_addr().context("the server's address")?);
    super::emit(&format!("viewer at {url} (Ctrl-C stops it)\n"))?;
    if args.open {
        if let Err(e) = std::process::Command::new("xdg-open").arg(&url).spawn() {
            log::warn!("cannot open a browser (xdg-open: {e}); open {url} by hand");
        }
    }
    Arc::new(Viewer::new(files)).serve(listener)
}
