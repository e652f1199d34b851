//! A recording as MCAP, for Foxglove and other MCAP viewers: one message per control period on
//! the channel `/tidebench/<controller>/period`, a JSON object with every column of the
//! recording (`{"t_s": .., "y_cm": .., ..., "health": "ok"}`; the units in the schema's
//! descriptions and the channel metadata `unit.<column>`), log time = the period's time; the
//! scenario and model files as attachments, the verdicts as metadata. Numbers that are not
//! finite are written as null and counted.

use crate::columns::Columns;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// What goes into the file besides the columns.
#[derive(Clone, Debug, Default)]
pub struct McapExtras {
    /// Name of the time column (seconds).
    pub time_column: String,
    /// Prefix of every topic, e.g. `/tidebench/i-pi-rule`.
    pub topic_prefix: String,
    /// (name, media type, bytes), e.g. the scenario and model files.
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// Named metadata records (e.g. "verdicts").
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

/// What was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct McapStats {
    /// Channels written: one, `<prefix>/period`.
    pub channels: usize,
    /// Messages written: one per placed row (control period), carrying every column.
    pub messages: u64,
    /// Values that were not finite (written as null).
    pub non_finite: u64,
    /// Rows whose time was not finite and could not be placed (not written).
    pub dropped_rows: u64,
}

/// Failure to write the MCAP file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct McapError {
    /// The MCAP file.
    pub path: String,
    /// What went wrong (the writer's or the file system's message).
    pub message: String,
}

/// The unit a column name ends with (`..._cm`, `..._cm_per_s`, `..._l_per_s`, `..._mm`,
/// `..._steps`, `..._s`, `..._a`), or "1" for flags and counters.
pub fn unit_of(column: &str) -> &'static str {
    const UNITS: [(&str, &str); 7] = [
        ("_cm_per_s", "cm/s"),
        ("_l_per_s", "L/s"),
        ("_cm", "cm"),
        ("_mm", "mm"),
        ("_steps", "steps"),
        ("_s", "s"),
        ("_a", "A"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| column.ends_with(suffix))
        .map(|(_, u)| *u)
        .unwrap_or("1")
}

/// The topic of a recording's one channel: `<prefix>/period`.
pub fn period_topic(prefix: &str) -> String {
    format!("{prefix}/period")
}

/// The JSON schema of one period's message: every column a property, numbers (null when not
/// finite) with their unit, text columns (`health`) as strings. Foxglove plots a property by
/// its path, `<topic>.<column>`.
fn period_schema(cols: &Columns) -> serde_json::Value {
    let props: serde_json::Map<String, serde_json::Value> = cols
        .names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let p = if cols.text[i].is_some() {
                serde_json::json!({ "type": "string" })
            } else {
                let unit = unit_of(name);
                serde_json::json!({ "type": ["number", "null"], "description": format!("{name} [{unit}]") })
            };
            (name.clone(), p)
        })
        .collect();
    serde_json::json!({
        "type": "object",
        "title": "tidebench.Period",
        "description": "one control period of a tidebench run: every signal of the recording",
        "properties": props
    })
}

/// Writes `cols` as MCAP at `path`: one message per row on `<prefix>/period`, then the
/// attachments and metadata of `extras` ([`OpenMcap::begin`], then [`OpenMcap::finish`]).
pub fn write_mcap(
    path: &Path,
    cols: &Columns,
    extras: &McapExtras,
) -> Result<McapStats, McapError> {
    OpenMcap::begin(path, cols, &extras.time_column, &extras.topic_prefix)?.finish(extras)
}

type Writer = mcap::Writer<BufWriter<std::fs::File>>;

/// An MCAP whose messages are written and whose attachments and metadata are not yet (a run's
/// verdicts are known only after every controller has run, its messages as soon as its own
/// run has). It is written as `<path>.tmp`, renamed to `path` by [`OpenMcap::finish`]: one
/// dropped unfinished leaves no file.
pub struct OpenMcap {
    writer: Option<Writer>,
    tmp: PathBuf,
    path: PathBuf,
    stats: McapStats,
}

impl OpenMcap {
    /// Starts the MCAP of `cols` at `path` and writes its schema, its channel
    /// `<topic_prefix>/period` (with each column's unit) and one message per row whose
    /// `time_column` is a finite time >= 0.
    pub fn begin(
        path: &Path,
        cols: &Columns,
        time_column: &str,
        topic_prefix: &str,
    ) -> Result<OpenMcap, McapError> {
        let tmp = path.with_extension("mcap.tmp");
        let err = mcap_err(path);
        let t = cols
            .get(time_column)
            .ok_or_else(|| err(format!("no time column `{time_column}`")))?;
        let file = std::fs::File::create(&tmp).map_err(|e| err(e.to_string()))?;
        let mut open = OpenMcap {
            writer: None,
            tmp,
            path: path.to_path_buf(),
            stats: McapStats {
                channels: 1,
                messages: 0,
                non_finite: 0,
                dropped_rows: 0,
            },
        };
        // zstd at level 1 on the calling thread: the MCAPs are written beside the figures and
        // the runs, one core each, and level 1 keeps most of the ratio (a recording: 2.2 MB at
        // the default level)
        let w = open.writer.insert(
            mcap::WriteOptions::new()
                .compression(Some(mcap::Compression::Zstd))
                .compression_level(1)
                .compression_threads(0)
                .create(BufWriter::new(file))
                .map_err(|e| err(e.to_string()))?,
        );
        let cid = channel(w, cols, topic_prefix).map_err(|e| err(e.to_string()))?;
        let mut msg = String::with_capacity(64 * cols.names.len());
        for (row, ts) in t.iter().enumerate() {
            if !ts.is_finite() || *ts < 0.0 {
                open.stats.dropped_rows += 1;
                continue;
            }
            open.stats.non_finite += period_message(&mut msg, cols, row);
            let log_time = (ts * 1e9).round() as u64;
            let header = mcap::records::MessageHeader {
                channel_id: cid,
                sequence: row as u32,
                log_time,
                publish_time: log_time,
            };
            w.write_to_known_channel(&header, msg.as_bytes())
                .map_err(|e| err(e.to_string()))?;
            open.stats.messages += 1;
        }
        Ok(open)
    }

    /// Writes the attachments and metadata of `extras` (its time column and topic prefix are
    /// [`OpenMcap::begin`]'s), ends the file and puts it in place.
    pub fn finish(mut self, extras: &McapExtras) -> Result<McapStats, McapError> {
        let err = mcap_err(&self.path);
        let Some(mut w) = self.writer.take() else {
            return Err(err("finished twice".into()));
        };
        for (name, media_type, data) in &extras.attachments {
            w.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.clone(),
                media_type: media_type.clone(),
                data: Cow::Borrowed(data),
            })
            .map_err(|e| err(e.to_string()))?;
        }
        for (name, m) in &extras.metadata {
            w.write_metadata(&mcap::records::Metadata {
                name: name.clone(),
                metadata: m.clone(),
            })
            .map_err(|e| err(e.to_string()))?;
        }
        w.finish().map_err(|e| err(e.to_string()))?;
        // the buffer's last bytes flushed here, their error reported (a drop would lose it)
        w.into_inner()
            .into_inner()
            .map_err(|e| err(e.error().to_string()))?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| err(e.to_string()))?;
        Ok(self.stats)
    }
}

impl Drop for OpenMcap {
    /// An MCAP not finished (its run's publishing failed) is removed, not left without its
    /// metadata.
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            drop(w);
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The MCAP error of `path` with a message.
fn mcap_err(path: &Path) -> impl Fn(String) -> McapError + '_ {
    move |message| McapError {
        path: path.display().to_string(),
        message,
    }
}

/// Adds the period schema and the channel `<topic_prefix>/period` (each column's unit as
/// channel metadata); returns the channel's id.
fn channel(w: &mut Writer, cols: &Columns, topic_prefix: &str) -> Result<u16, mcap::McapError> {
    let sid = w.add_schema(
        "tidebench.Period",
        "jsonschema",
        period_schema(cols).to_string().as_bytes(),
    )?;
    let mut meta = BTreeMap::new();
    for name in &cols.names {
        meta.insert(format!("unit.{name}"), unit_of(name).to_string());
    }
    w.add_channel(sid, &period_topic(topic_prefix), "json", &meta)
}

/// Row `row` of `cols` as one JSON object into `msg`; returns how many of its numbers were not
/// finite (written as null). Column names are the recorder's (letters, digits, `_`): no escaping
/// needed; text cells go through serde_json.
fn period_message(msg: &mut String, cols: &Columns, row: usize) -> u64 {
    let mut buf = ryu::Buffer::new();
    let mut non_finite = 0;
    msg.clear();
    msg.push('{');
    for (i, name) in cols.names.iter().enumerate() {
        if i > 0 {
            msg.push(',');
        }
        msg.push('"');
        msg.push_str(name);
        msg.push_str("\":");
        match &cols.text[i] {
            Some(text) => {
                let cell = serde_json::Value::String(text[row].clone());
                msg.push_str(&cell.to_string());
            }
            None => {
                let v = cols.data[i][row];
                if v.is_finite() {
                    // the recording's own digits when they are a JSON number (the recorder
                    // prints ryu's shortest round trip, so they are this very value); else ryu
                    match cols.cell_text(i, row).filter(|t| is_json_number(t)) {
                        Some(digits) => msg.push_str(digits),
                        None => msg.push_str(buf.format_finite(v)),
                    }
                } else {
                    msg.push_str("null");
                    non_finite += 1;
                }
            }
        }
    }
    msg.push('}');
    non_finite
}

/// Whether `s` is a number by JSON's grammar (RFC 8259 section 6):
/// `-? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?`; `.5`, `1.`, `+1`, `inf` are not.
fn is_json_number(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = usize::from(b.first() == Some(&b'-'));
    let digits = |i: &mut usize| {
        let from = *i;
        while b.get(*i).is_some_and(u8::is_ascii_digit) {
            *i += 1;
        }
        *i - from
    };
    match b.get(i) {
        Some(b'0') => i += 1,
        Some(c) if c.is_ascii_digit() => {
            digits(&mut i);
        }
        _ => return false,
    }
    if b.get(i) == Some(&b'.') {
        i += 1;
        if digits(&mut i) == 0 {
            return false;
        }
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
    }
    i == b.len()
}

/// What an MCAP file carries besides its messages: its attachments (name, bytes) and its
/// metadata records (name, key-value map), in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct McapProvenance {
    /// (name, bytes) of every attachment, e.g. `scenario.toml` and `model.toml`.
    pub attachments: Vec<(String, Vec<u8>)>,
    /// (name, records) of every metadata record, e.g. `run` and `verdicts`.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

impl McapProvenance {
    /// The attachment called `name`, if any.
    pub fn attachment(&self, name: &str) -> Option<&[u8]> {
        self.attachments
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, d)| d.as_slice())
    }

    /// The value of `key` in the metadata record called `record`, if any.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(n, _)| n == record)
            .and_then(|(_, m)| m.get(key))
            .map(String::as_str)
    }
}

/// Reads the attachments and metadata of the MCAP file at `path` (through its summary
/// section's indexes: a file that was cut short, without a summary, is an error).
pub fn read_provenance(path: &Path) -> Result<McapProvenance, McapError> {
    let err = |message: String| McapError {
        path: path.display().to_string(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| err(e.to_string()))?
        .ok_or_else(|| err("no summary section (a file cut short?)".into()))?;
    let mut out = McapProvenance::default();
    for i in &summary.attachment_indexes {
        let a = mcap::read::attachment(&bytes, i).map_err(|e| err(e.to_string()))?;
        out.attachments.push((a.name, a.data.into_owned()));
    }
    for i in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, i).map_err(|e| err(e.to_string()))?;
        out.metadata.push((m.name, m.metadata));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_column_suffix() {
        assert_eq!(unit_of("dyr_cm_per_s"), "cm/s");
        assert_eq!(unit_of("true_inlet_flow_l_per_s"), "L/s");
        assert_eq!(unit_of("y_cm"), "cm");
        assert_eq!(unit_of("u_steps"), "steps");
        assert_eq!(unit_of("saturated"), "1");
    }

    #[test]
    fn written_file_reads_back_with_every_channel_attachment_and_metadata() {
        let cols = Columns::parse(
            "t_s,y_cm,u_steps,health\n0,1.5,10,ok\n0.1,NaN,11,ok\n0.2,2.5,12,ok\n",
            "x",
        )
        .unwrap();
        let path =
            std::env::temp_dir().join(format!("tidebench-mcap-unit-{}.mcap", std::process::id()));
        let mut verdicts = BTreeMap::new();
        verdicts.insert("itse_cm2_s2".to_string(), "pass".to_string());
        let extras = McapExtras {
            time_column: "t_s".into(),
            topic_prefix: "/tidebench/test".into(),
            attachments: vec![(
                "scenario.toml".into(),
                "application/toml".into(),
                b"[scenario]".to_vec(),
            )],
            metadata: vec![("verdicts".into(), verdicts)],
        };
        let stats = write_mcap(&path, &cols, &extras).unwrap();
        assert_eq!(
            stats,
            McapStats {
                channels: 1,
                messages: 3,
                non_finite: 1,
                dropped_rows: 0
            }
        );
        let bytes = std::fs::read(&path).unwrap();
        let mut got = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert_eq!(m.channel.topic, "/tidebench/test/period");
            assert_eq!(
                m.channel.metadata.get("unit.y_cm").map(|s| s.as_str()),
                Some("cm")
            );
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            got.push(v);
        }
        assert_eq!(got.len(), 3);
        assert_eq!(got[0]["y_cm"], 1.5);
        assert_eq!(got[1]["y_cm"], serde_json::Value::Null);
        assert_eq!(got[2]["u_steps"], 12.0);
        assert_eq!(got[2]["health"], "ok");
        assert_eq!(got[2]["t_s"], 0.2);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert_eq!(summary.attachment_indexes.len(), 1);
        assert_eq!(summary.metadata_indexes.len(), 1);
        let p = read_provenance(&path).unwrap();
        assert_eq!(p.attachment("scenario.toml"), Some(&b"[scenario]"[..]));
        assert_eq!(p.meta("verdicts", "itse_cm2_s2"), Some("pass"));
        assert_eq!(p.attachment("model.toml"), None);
    }

    #[test]
    fn only_numbers_by_jsons_grammar_are_json_numbers() {
        for yes in [
            "0",
            "-0.0",
            "1.5",
            "1008892",
            "1e-7",
            "3.0000000000000004",
            "2E+5",
            "-1.25e10",
        ] {
            assert!(is_json_number(yes), "{yes}");
        }
        for no in [
            "", "-", ".5", "1.", "+1", "01", "1e", "1e+", "inf", "NaN", "1.5x", " 1",
        ] {
            assert!(!is_json_number(no), "{no}");
        }
    }

    /// Every message of `cols` written as MCAP, as (raw bytes, parsed JSON).
    fn messages(cols: &Columns, tag: &str) -> Vec<(String, serde_json::Value)> {
        let path =
            std::env::temp_dir().join(format!("tidebench-mcap-{tag}-{}.mcap", std::process::id()));
        let extras = McapExtras {
            time_column: "t_s".into(),
            topic_prefix: "/tidebench/test".into(),
            ..McapExtras::default()
        };
        write_mcap(&path, cols, &extras).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                let raw = String::from_utf8(m.data.to_vec()).unwrap();
                let v = serde_json::from_str(&raw).unwrap();
                (raw, v)
            })
            .collect()
    }

    #[test]
    fn messages_from_kept_cells_carry_the_recordings_digits_and_reformat_what_json_refuses() {
        let csv = "t_s,y_cm,u_steps\n0,.5,1008892\n0.1,1e-7,1.\n0.2,3.0000000000000004,-0.0\n";
        let kept = Columns::parse_keeping_cells(csv, "x").unwrap();
        let plain = Columns::parse(csv, "x").unwrap();
        assert_eq!(kept.cell_text(1, 1), Some("1e-7"));
        assert_eq!(
            plain.cell_text(1, 1),
            None,
            "the instrument: plain parsing keeps no text"
        );
        let (with, without) = (messages(&kept, "kept"), messages(&plain, "plain"));
        assert_eq!(with.len(), 3);
        for (row, ((raw, v), (_, w))) in with.iter().zip(&without).enumerate() {
            for (c, name) in kept.names.iter().enumerate() {
                let x = kept.data[c][row];
                assert_eq!(
                    v[name].as_f64().map(f64::to_bits),
                    Some(x.to_bits()),
                    "{raw}"
                );
                let reformatted = w[name].as_f64().map(f64::to_bits);
                assert_eq!(
                    reformatted,
                    Some(x.to_bits()),
                    "kept and re-formatted: one value"
                );
            }
        }
        assert!(with[1].0.contains("\"y_cm\":1e-7"), "{}", with[1].0);
        assert!(
            with[0].0.contains("\"u_steps\":1008892,")
                || with[0].0.ends_with("\"u_steps\":1008892}")
        );
        assert!(
            with[0].0.contains("\"y_cm\":0.5"),
            "`.5` is no JSON number: ryu writes it"
        );
        assert!(
            with[1].0.contains("\"u_steps\":1.0"),
            "`1.` neither: {}",
            with[1].0
        );
    }
}
