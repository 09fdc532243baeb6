//! `vkwave scenes`: the built-in scenes, or one scene as JSON.

use super::*;

/// `vkwave scenes`' options.
#[derive(clap::Args)]
pub(super) struct ScenesArgs {
    /// Built-in scene name or scene file to print as JSON (for other
    /// renderers, such as the reference comparison in tests/reference/).
    #[arg(long)]
    pub(super) dump: Option<String>,
}

/// Lists the built-in scenes, or prints the one --dump names (every
/// instance's copy placed: other renderers get no instancing).
pub(super) fn run(args: ScenesArgs) -> anyhow::Result<()> {
    match args.dump {
        Some(name) => {
            let scene = Scene::load(&name)?.flattened()?;
            let json = vkwave::scene::export::to_json(&scene);
            println!("{}", serde_json::to_string_pretty(&json)?);
        }
        None => {
            for (name, what) in vkwave::scene::builtin::DESCRIPTIONS {
                println!("{name:10} {what}");
            }
        }
    }
    Ok(())
}
