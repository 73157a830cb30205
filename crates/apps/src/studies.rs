//! The studies behind `sinew eye` and `sinew reproduce`, with their console summaries.

use std::path::{Path, PathBuf};

use crate::cli::{ensure_dir, progress, say};
use crate::error::Result;
use crate::eye::{EyeOptions, EyeResults};
use crate::report::{HtmlSection, html_page, write_file};

/// `sinew eye`: study A into `out`.
pub fn eye(model: Option<PathBuf>, out: &Path, quiet: bool) -> Result<EyeResults> {
    ensure_dir(out)?;
    let bar = progress(quiet, "eye");
    let report = |stage: &str, f: f64| {
        bar.set_message(format!("eye: {stage}"));
        bar.set_position((f * 1000.0) as u64);
    };
    let options = EyeOptions {
        model,
        out_dir: Some(out.to_path_buf()),
        progress: Some(&report),
        ..EyeOptions::default()
    };
    let results = crate::eye::run_full(&options)?;
    bar.finish_and_clear();
    let s = &results.summary;
    say(format!(
        "eye: model {}, {} frames, {} saccades",
        s.model,
        s.frames,
        s.saccades.len()
    ));
    if let Some(d) = s.moment_arm_max_diff_vs_opensim {
        say(format!(
            "  moment arms vs OpenSim 4.6: max |Δr| = {d:.2e} m"
        ));
    }
    say(format!(
        "  Listing torsion ≤ {:.1e}°, half-angle tilt {}, forward check ≤ {:.3}°",
        s.max_listing_torsion_deg,
        s.half_angle_tilt_deg
            .map_or("n/a".to_string(), |t| format!("{t:.4}°")),
        s.forward_max_error_deg
    ));
    say(format!(
        "  steady activations after the first saccade (LR MR SR IR SO IO): {:.4?}",
        s.steady_activations_after_first_saccade
    ));
    say(format!(
        "  ID + static optimisation {:.0} µs/frame; whole study {:.2} s; outputs in {}",
        s.static_optimization_us_per_frame,
        s.total_seconds,
        out.display()
    ));
    Ok(results)
}

/// `sinew reproduce`: every study on the bundled data, `out/index.html` linking their sections.
pub fn reproduce(out: &Path, quiet: bool) -> Result<()> {
    ensure_dir(out)?;
    let eye_dir = out.join("eye");
    let results = eye(None, &eye_dir, quiet)?;
    let manipulator_dir = out.join("manipulator");
    let study_c = crate::manipulator::run(&[], &manipulator_dir, quiet)?;
    let study_b = crate::neuromuscular::study::run(&out.join("neuromuscular"), quiet)?;
    let mut intro = HtmlSection::default();
    intro.paragraph(
        "Sinew reproduction report: study A (extraocular muscles on SO(3), UPAT eye model), \
         study B (whole-body neuromuscular network, 520-muscle full-body model on walk3d) and \
         study C (mobile rigid–flexible manipulator, four configurations), all on the bundled \
         data.",
    );
    let eye = crate::eye::report_section(&results)?.with_prefix("eye/");
    let manipulator = crate::manipulator::report_section(&study_c)?.with_prefix("manipulator/");
    let neuromuscular =
        crate::neuromuscular::study::report_section(&study_b)?.with_prefix("neuromuscular/");
    let page = html_page(
        "Sinew: reproduced studies",
        &[intro, eye, neuromuscular, manipulator],
    );
    let index = out.join("index.html");
    write_file(&index, page)?;
    say(format!("reproduce: report in {}", index.display()));
    Ok(())
}
