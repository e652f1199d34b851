//! A recording opens in a spreadsheet on its default import: LibreOffice Calc (headless, its CSV
//! filter's defaults) turns it into a workbook whose every numeric cell is a number, not text,
//! equal to the recording's value to the 15 significant digits a spreadsheet keeps.

use crate::common::{tidebench_outside, tmp};
use std::path::Path;

/// `soffice`, if this machine has LibreOffice (Debian's libreoffice-calc-nogui).
fn soffice() -> Option<&'static str> {
    ["soffice", "libreoffice"].into_iter().find(|p| {
        std::process::Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// The parts `name` of the workbook at `xlsx` (a zip), unpacked by python3's zipfile.
fn unzip(xlsx: &Path, name: &str) -> String {
    let o = std::process::Command::new("python3")
        .args([
            "-c",
            "import sys, zipfile; sys.stdout.write(zipfile.ZipFile(sys.argv[1]).read(sys.argv[2]).decode())",
        ])
        .arg(xlsx)
        .arg(name)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// One cell of the sheet: its type (`n` number, `s` shared string, ...) and its `<v>` text.
struct Cell {
    kind: String,
    value: String,
}

/// The sheet's rows of cells, in order.
fn sheet_rows(xml: &str) -> Vec<Vec<Cell>> {
    let doc = roxmltree::Document::parse(xml).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("row"))
        .map(|row| {
            row.children()
                .filter(|c| c.has_tag_name("c"))
                .map(|c| Cell {
                    kind: c.attribute("t").unwrap_or("n").to_string(),
                    value: c
                        .children()
                        .find(|v| v.has_tag_name("v"))
                        .and_then(|v| v.text())
                        .unwrap_or("")
                        .to_string(),
                })
                .collect()
        })
        .collect()
}

#[test]
fn libreoffice_calc_opens_a_recording_on_its_defaults_with_every_number_a_number() {
    let Some(soffice) = soffice() else {
        return testkit::require(
            "LibreOffice Calc (apt-get install libreoffice-calc-nogui)",
            "`soffice --version` does not run",
        );
    };
    let dir = tmp("spreadsheet");
    let out = dir.join("run");
    let (code, stdout, stderr) =
        tidebench_outside(&["run", "--duration-s", "30", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let csv = out.join("recording-i-pi-rule.csv");
    let profile = format!("file://{}", dir.join("lo-profile").display());
    let o = std::process::Command::new(soffice)
        .args(["--headless", "--norestore"])
        .arg(format!("-env:UserInstallation={profile}"))
        .args(["--convert-to", "xlsx", "--outdir"])
        .arg(&dir)
        .arg(&csv)
        .output()
        .unwrap();
    let xlsx = dir.join("recording-i-pi-rule.xlsx");
    assert!(
        xlsx.is_file(),
        "soffice wrote no workbook: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let want = reports::columns::Columns::parse(&text, "recording").unwrap();
    let rows = sheet_rows(&unzip(&xlsx, "xl/worksheets/sheet1.xml"));
    // the instrument: the header row is text (shared strings), as a number column never is
    assert!(rows[0].iter().all(|c| c.kind == "s"), "the header is text");
    assert_eq!(
        rows.len(),
        1 + want.rows(),
        "a row per period and the header"
    );
    assert_eq!(want.rows(), 300);
    for (r, row) in rows[1..].iter().enumerate() {
        assert_eq!(
            row.len(),
            want.names.len(),
            "row {}: a cell per column",
            r + 2
        );
        for (c, cell) in row.iter().enumerate() {
            let name = &want.names[c];
            if want.text[c].is_some() {
                assert_eq!(cell.kind, "s", "{name} (text) row {}", r + 2);
                continue;
            }
            assert_eq!(cell.kind, "n", "{name} row {} is a number", r + 2);
            let got: f64 = cell.value.parse().unwrap();
            let x = want.data[c][r];
            assert!(
                (got - x).abs() <= 1e-14 * x.abs().max(1e-300),
                "{name} row {}: the spreadsheet has {got}, the recording {x}",
                r + 2
            );
        }
    }
}
