//! `vkwave merge`: tiles and seed passes into one image.

use super::*;

/// `vkwave merge`: tiles into the image, or seed passes into one average.
pub(super) fn merge(
    output: &Path,
    inputs: &[PathBuf],
    average: bool,
    display: Display,
) -> anyhow::Result<()> {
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
