//! Parquet recordings: written beside the CSV from the CSV read back, read back by the parquet
//! crate's own reader with every column of the CSV under its name, typed (the fault bit masks
//! too), every value the CSV's (floats bit for bit), and the units and end record as metadata.

use arrow_array::{Array, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use reports::columns::Columns;

/// Column `i` of `b` as the f64s (or text) a [`Columns`] holds, whatever its Parquet type,
/// appended to `nums` (or `text`).
fn push_cells(b: &RecordBatch, i: usize, nums: &mut Vec<f64>, text: &mut Vec<String>) {
    let a = b.column(i).as_any();
    if let Some(f) = a.downcast_ref::<Float64Array>() {
        nums.extend(f.values().iter());
    } else if let Some(u) = a.downcast_ref::<UInt64Array>() {
        nums.extend(u.values().iter().map(|v| *v as f64));
    } else if let Some(s) = a.downcast_ref::<Int64Array>() {
        nums.extend(s.values().iter().map(|v| *v as f64));
    } else {
        let t = a.downcast_ref::<StringArray>().expect("a Utf8 column");
        text.extend((0..t.len()).map(|r| t.value(r).to_string()));
    }
}

/// Column `i` of every batch, in order: (numbers, text).
fn cells(batches: &[RecordBatch], i: usize) -> (Vec<f64>, Vec<String>) {
    let (mut nums, mut text) = (Vec::new(), Vec::new());
    for b in batches {
        push_cells(b, i, &mut nums, &mut text);
    }
    (nums, text)
}

#[test]
fn parquet_recording_reads_back_as_the_csv_typed_with_units_and_end_record() {
    let (_, summary, out) = crate::common::run_rule_ipi_alone("faults-actuator.toml", "parquet");
    let recordings = bench_rig::mcaps::read_recordings(&summary, &out).unwrap();
    let written = bench_rig::parquets::write(&summary, &out, &recordings).unwrap();
    let csv = out.join(&summary.controllers[0].run.recording);
    let cols = Columns::read(&csv).unwrap();
    assert_eq!(written[0].1.rows, cols.rows() as u64);
    // the instrument: the scenario has faults, so the bit-mask columns are there
    assert!(cols.get("fault_effect").is_some(), "{:?}", cols.names);
    let file = std::fs::File::open(bench_rig::parquets::parquet_path(&csv)).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let kv = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .clone();
    let meta = |k: &str| kv.iter().find(|p| p.key == k).and_then(|p| p.value.clone());
    let end = bench_rig::recording::end::read(&csv).unwrap().unwrap();
    assert_eq!(meta("end.rows"), Some(end.rows.to_string()));
    assert_eq!(
        meta("end.digest"),
        Some(summary.controllers[0].run.digest.clone())
    );
    assert_eq!(meta("scenario").as_deref(), Some("faults-actuator"));
    assert_eq!(meta("unit.true_inlet_flow_l_per_s").as_deref(), Some("L/s"));
    let batches: Vec<RecordBatch> = builder.build().unwrap().map(Result::unwrap).collect();
    let b = &batches[0];
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, cols.names);
    for (i, name) in cols.names.iter().enumerate() {
        let (nums, text) = cells(&batches, i);
        match &cols.text[i] {
            Some(t) => assert_eq!(&text, t, "{name}"),
            None => {
                let bits = |v: &[f64]| -> Vec<u64> {
                    v.iter()
                        .map(|x| if x.is_nan() { 0 } else { x.to_bits() })
                        .collect()
                };
                assert_eq!(bits(&nums), bits(&cols.data[i]), "{name}");
            }
        }
    }
    let kind = |n: &str| {
        b.schema()
            .field_with_name(n)
            .unwrap()
            .data_type()
            .to_string()
    };
    assert_eq!(kind("seq"), "UInt64");
    assert_eq!(kind("u_steps"), "Int64");
    assert_eq!(kind("fault_active"), "UInt64");
    assert_eq!(kind("y_cm"), "Float64");
    assert_eq!(kind("health"), "Utf8");
}
