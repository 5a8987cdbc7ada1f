//! `btf completions SHELL` and `btf man -o DIR`: shell completions and man pages, both
//! generated from the clap definitions, so they cannot drift from the parser.

use std::path::PathBuf;

use anyhow::Context;

use super::emit;

/// Print a shell completion script.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf completions bash > ~/.local/share/bash-completion/completions/btf\n  \
    btf completions zsh > ~/.zfunc/_btf\n  \
    btf completions fish > ~/.config/fish/completions/btf.fish")]
pub struct CompletionArgs {
    /// bash, zsh, fish, elvish or powershell.
    pub shell: clap_complete::Shell,
}

/// Write man pages.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf man -o ~/.local/share/man/man1 && man btf-reconstruct")]
pub struct ManArgs {
    /// Folder for the pages: btf.1 and btf-COMMAND.1 for every command.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
}

/// Prints the completion script of `cli` for a shell.
pub fn completions(args: CompletionArgs, mut cli: clap::Command) -> anyhow::Result<()> {
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut cli, "btf", &mut script);
    emit(&String::from_utf8(script).context("the completion script is UTF-8")?)
}

/// Writes `btf.1` and one page per subcommand of `cli` into the folder.
pub fn man(args: ManArgs, cli: clap::Command) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let cli = cli.name("btf");
    let mut pages = vec![("btf".to_string(), cli.clone())];
    for sub in cli.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("btf-{}", sub.get_name());
        pages.push((name.clone(), sub.clone().name(name)));
    }
    for (name, command) in &pages {
        let mut page = Vec::new();
        clap_mangen::Man::new(command.clone()).render(&mut page)?;
        let path = args.output.join(format!("{name}.1"));
        btf_io::write_atomic(&path, &page)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    emit(&format!("wrote {} man pages to {}\n", pages.len(), args.output.display()))
}
