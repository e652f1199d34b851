//! Each concealed case's footprint in noise units (inlet probe, weir pot, sea probe):
//! `cargo run --release -p bench-rig --example signatures [CASE...]` from the repository root
//! (only the named cases of `bench_rig::conceal::own::suite` when given).
fn main() {
    let text = match std::fs::read_to_string("models/padova-flume.toml") {
        Ok(t) => t,
        Err(e) => {
            eprintln!("run from the repository root: models/padova-flume.toml: {e}");
            std::process::exit(2);
        }
    };
    let want: Vec<String> = std::env::args().skip(1).collect();
    for case in bench_rig::conceal::own::suite(1440.0) {
        if !want.is_empty() && !want.contains(&case.name) {
            continue;
        }
        match bench_rig::conceal::own::signature_in_noise_units(&text, &case) {
            Ok(s) => println!(
                "{:<20} inlet {:>7.2}  weir_pot {:>7.2}  sea {:>7.2}",
                case.name, s[0], s[1], s[2]
            ),
            Err(e) => println!("{:<20} error: {e}", case.name),
        }
    }
}
