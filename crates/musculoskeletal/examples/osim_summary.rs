//! Prints what the importer read from an `.osim` file.
#![allow(clippy::print_stdout)]
fn main() {
    for p in std::env::args().skip(1) {
        match musculoskeletal::osim::import(&p) {
            Ok(m) => {
                println!(
                    "{p}: v{} bodies {} coords {} couplers {} muscles {} wraps {} actuators {} cforces {} groups {} markers {} skipped {} warnings {}",
                    m.version,
                    m.skeleton.bodies.len(),
                    m.coordinates.len(),
                    m.couplers.len(),
                    m.muscles.len(),
                    m.wrap_objects.len(),
                    m.actuators.len(),
                    m.coordinate_forces.len(),
                    m.groups.len(),
                    m.markers.len(),
                    m.report.skipped.len(),
                    m.report.warnings.len()
                );
                for s in &m.report.skipped {
                    println!("   skipped {} {} ({})", s.class, s.name, s.reason);
                }
                for w in m.report.warnings.iter().take(3) {
                    println!("   warn {w}");
                }
                match skeleton::Model::new(m.skeleton.clone()) {
                    Ok(sk) => println!("   skeleton ok nq {} nv {}", sk.nq(), sk.nv()),
                    Err(e) => println!("   skeleton error {e}"),
                }
            }
            Err(e) => println!("{p}: ERROR {e}"),
        }
    }
}
