//! `vkwave merge`: tiles and seed passes into one image.

use super::*;

/// `vkwave merge`'s options.
#[derive(clap::Args)]
pub(super) struct MergeArgs {
    /// The merged image: `.exr` (with the merged metadata) or `.png`.
    output: PathBuf,
    /// EXR files written by `vkwave render` (tiles, or whole images with
    /// --average).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Average whole images rendered with different seeds, weighted by
    /// their spp: one image of the summed spp, in expectation.
    #[arg(long)]
    average: bool,
    /// PNG tonemapper.
    #[arg(long, value_enum, default_value_t = Tonemap::Clamp)]
    tonemap: Tonemap,
    /// PNG exposure in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
}

/// `vkwave merge`: tiles into the image, or seed passes into one average.
pub(super) fn run(args: MergeArgs) -> anyhow::Result<()> {
    let MergeArgs {
        output,
        inputs,
        average,
        tonemap,
        exposure,
    } = args;
    let (output, inputs) = (output.as_path(), inputs.as_slice());
    let display = Display { tonemap, exposure };
    let format = Film::check_output_path(output)?;
    let start = Instant::now();
    let parts = inputs
        .iter()
        .map(|p| vkwave::farm::read_exr(p))
        .collect::<vkwave::Result<Vec<_>>>()?;
    let (film, meta) = if average {
        vkwave::farm::average(&parts)?
    } else {
        vkwave::farm::merge_tiles(&parts)?
    };
    if format == image::ImageFormat::OpenExr {
        vkwave::farm::write_exr(output, &film, &meta)?;
    } else {
        film.write_with(output, &display)?;
    }
    eprintln!(
        "wrote {} ({}x{}, {} spp{}) from {} {} in {:.2} s",
        output.display(),
        meta.width,
        meta.height,
        meta.spp_min,
        if average {
            format!(", seeds {:?}", meta.seeds)
        } else {
            String::new()
        },
        parts.len(),
        if average { "passes" } else { "tiles" },
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
