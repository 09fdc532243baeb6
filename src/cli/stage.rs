//! `vkwave stage`: a scene file and every file it reads, copied into one
//! folder with their relative layout, so that a render farm's tasks read
//! it from shared storage.

use super::*;

/// `vkwave stage`'s options.
#[derive(clap::Args)]
pub(super) struct StageArgs {
    /// Built-in scene name (nothing to copy) or a .gltf / .glb / .toml path.
    scene: String,
    /// The folder to copy into (made if missing).
    dir: PathBuf,
    /// List the files the scene reads, copy nothing.
    #[arg(long)]
    list: bool,
}

/// Copies the scene and the files it reads (buffers, images, included glTF
/// files) under `dir`, keeping their paths relative to the folder that holds
/// them all, and prints the staged scene's path: what the tasks render. A
/// built-in scene is printed as it is.
pub(super) fn run(args: StageArgs) -> anyhow::Result<()> {
    let Some(files) = Scene::files(&args.scene)? else {
        println!("{}", args.scene);
        return Ok(());
    };
    let files: Vec<PathBuf> = files
        .iter()
        .map(|f| {
            f.canonicalize()
                .with_context(|| format!("'{}' reads {}", args.scene, f.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    // The deepest folder holding every file.
    let mut root = files[0].parent().unwrap_or(Path::new("/")).to_path_buf();
    while !files.iter().all(|f| f.starts_with(&root)) {
        if !root.pop() {
            break;
        }
    }
    if args.list {
        for f in &files {
            println!("{}", f.display());
        }
        return Ok(());
    }
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        let to = args.dir.join(rel);
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot make {}", parent.display()))?;
        }
        std::fs::copy(f, &to)
            .with_context(|| format!("cannot copy {} to {}", f.display(), to.display()))?;
    }
    let scene = args
        .dir
        .join(files[0].strip_prefix(&root).unwrap_or(&files[0]));
    eprintln!(
        "staged '{}' and {} file(s) it reads in {}",
        args.scene,
        files.len() - 1,
        args.dir.display()
    );
    println!("{}", scene.display());
    Ok(())
}
