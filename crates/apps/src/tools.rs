//! The OpenSim-like tools: `analyze` and `id`.

use std::path::Path;

use musculoskeletal::motion::Storage;

use crate::cli::{ensure_dir, progress, say};
use crate::error::Result;

/// `sinew analyze`: lengths and moment arms over a motion.
pub fn analyze(model_path: &Path, coordinates: &Path, out: &Path, quiet: bool) -> Result<()> {
    let model = crate::cli::import_model(model_path)?;
    let motion = Storage::from_file(coordinates)?;
    let bar = progress(quiet, "analyze");
    let result = musculoskeletal::tools::analyze(&model, &motion, &|f| {
        bar.set_position((f * 1000.0) as u64)
    })?;
    bar.finish_and_clear();
    ensure_dir(out)?;
    let inputs = [model_path, coordinates];
    result
        .lengths
        .write_sto_protecting(out.join("lengths.sto"), &inputs)?;
    for (name, table) in &result.moment_arms {
        table.write_sto_protecting(out.join(format!("moment_arms_{name}.sto")), &inputs)?;
    }
    say(format!(
        "analyze: {} muscles × {} frames; lengths and {} moment-arm tables in {}",
        model.nmuscle(),
        motion.nrow(),
        result.moment_arms.len(),
        out.display()
    ));
    Ok(())
}

/// `sinew id` from flags.
pub fn id(
    model_path: &Path,
    coordinates: &Path,
    external_loads: Option<&Path>,
    lowpass: Option<f64>,
    time_range: Option<(f64, f64)>,
    out: &Path,
    quiet: bool,
) -> Result<()> {
    let model = crate::cli::import_model(model_path)?;
    let motion = Storage::from_file(coordinates)?;
    let loads = crate::loads::LoadSource::new(&model, external_loads)?;
    let bar = progress(quiet, "inverse dyn.");
    let tau = musculoskeletal::tools::inverse_dynamics(
        &model,
        &motion,
        lowpass.filter(|c| *c > 0.0),
        time_range,
        &|t, q| loads.at(&model, t, q),
        &|f| bar.set_position((f * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let mut inputs = vec![model_path, coordinates];
    inputs.extend(external_loads);
    tau.write_sto_protecting(out, &inputs)?;
    say(format!(
        "id: {} frames × {} coordinates → {}",
        tau.nrow(),
        tau.ncol(),
        out.display()
    ));
    Ok(())
}

/// `sinew id --setup`: an OpenSim InverseDynamicsTool setup file.
pub fn id_setup(setup: &Path, quiet: bool) -> Result<()> {
    let s = crate::loads::id_setup(setup)?;
    id(
        &s.model,
        &s.coordinates,
        s.external_loads.as_deref(),
        s.lowpass,
        s.time_range,
        &s.output,
        quiet,
    )
}
