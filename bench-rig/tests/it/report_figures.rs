//! Every figure type of the run report is rendered for a shipped scenario and the files are
//! valid: each PNG decodes, each SVG parses as XML, report.html references only files that exist.
//! The report draws from the recordings read once by the caller.

use bench_rig::scenario;
use bench_rig::summary::{plant_for, run_scenario};
use std::path::Path;

#[test]
fn report_of_the_ebb_tide_renders_valid_png_svg_and_html() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let sc = scenario::load(&repo.join("scenarios/paper-ebb.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-report-{}", std::process::id()));
    let summary = run_scenario(&sc, &out, None).unwrap();
    let plant = plant_for(&sc, None).unwrap();
    let recordings = bench_rig::mcaps::read_recordings(&summary, &out).unwrap();
    let read: Vec<(&str, &reports::columns::Columns)> = summary
        .controllers
        .iter()
        .zip(&recordings)
        .map(|(c, cols)| (c.run.recording.as_str(), cols))
        .collect();
    let report = bench_rig::report::write(&sc, &plant, &summary, &read, &out).unwrap();
    for stem in [
        "level",
        "error",
        "error-after-transient",
        "command-pi-table-3",
        "command-i-pi-rule",
        "weir",
        "velocity-stage",
    ] {
        for ext in ["svg", "png"] {
            assert!(
                report.figures.contains(&out.join(format!("{stem}.{ext}"))),
                "{stem}.{ext} missing"
            );
        }
    }
    for f in &report.figures {
        let bytes = std::fs::read(f).unwrap();
        match f.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
                let mut reader = decoder
                    .read_info()
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                let mut buf = vec![0; reader.output_buffer_size()];
                let info = reader.next_frame(&mut buf).unwrap();
                // one panel, or the command above F-hat
                let (w, h) = reports::chart::SIZE;
                assert!(info.width == w && [h, 2 * h].contains(&info.height));
                // Not a blank canvas: some pixels are not white.
                assert!(
                    buf.chunks(3).any(|p| p != [255, 255, 255]),
                    "{} is blank",
                    f.display()
                );
            }
            Some("svg") => {
                let text = String::from_utf8(bytes).unwrap();
                let doc = roxmltree::Document::parse(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                assert_eq!(doc.root_element().tag_name().name(), "svg");
                assert!(doc
                    .descendants()
                    .any(|n| n.tag_name().name() == "polyline" || n.tag_name().name() == "circle"));
            }
            _ => panic!("unexpected figure {}", f.display()),
        }
    }
    let html = std::fs::read_to_string(&report.html).unwrap();
    let mut refs = 0;
    for attr in ["href=\"", "src=\""] {
        for part in html.split(attr).skip(1) {
            let target = &part[..part.find('"').unwrap()];
            if target.starts_with('#') || target.contains("://") {
                continue;
            }
            refs += 1;
            assert!(
                out.join(target).is_file(),
                "report.html references {target}, which does not exist"
            );
        }
    }
    assert!(refs >= 6, "only {refs} local references in report.html");
    // The ebb-dominated tide shows ps < 1 for a controller that tracks it (peak ebb velocity wins).
    let ipi = report
        .ps
        .iter()
        .find(|(n, _)| n == "i-PI (rule)")
        .unwrap()
        .1;
    assert!(ipi < 1.0, "ps = {ipi} on the ebb tide");
}
