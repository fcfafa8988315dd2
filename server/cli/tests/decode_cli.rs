//! `pursuit decode` prints the golden values of the real captures
//! (`shared/data/ardrone/README.md`; fixtures copied in `drone/tests/fixtures/`).

use std::process::Command;

use serde_json::Value;

fn fixture(name: &str) -> String {
    format!(
        "{}/../../drone/tests/fixtures/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// Run `pursuit decode KIND FILE` and parse its stdout.
fn decode(kind: &str, name: &str) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(["decode", kind, &fixture(name)])
        .output()
        .expect("run pursuit");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn layout(v: &Value) -> Vec<(u64, u64)> {
    v["options"]
        .as_array()
        .expect("options")
        .iter()
        .map(|o| {
            (
                o["tag"].as_u64().unwrap_or(999),
                o["size"].as_u64().unwrap_or(0),
            )
        })
        .collect()
}

fn decoded(v: &Value, tag: u64) -> &Value {
    let options = v["options"].as_array().expect("options");
    &options
        .iter()
        .find(|o| o["tag"] == tag)
        .expect("option present")["decoded"]
}

#[test]
fn navdata_full_gps_prints_the_golden_values() {
    let v = decode("navdata", "navdata_full_gps_2014.bin");
    assert_eq!(v["header"], "0x55667788");
    assert_eq!(v["state"]["hex"], "0x4f8000d0");
    assert_eq!(v["state"]["bits"]["command_ack"], true);
    assert_eq!(v["state"]["bits"]["navdata_demo"], false);
    assert_eq!(v["state"]["bits"]["navdata_bootstrap"], false);
    assert_eq!(v["state"]["bits"]["communication_watchdog"], true);
    assert_eq!(v["sequence"], 300_711);
    assert_eq!(v["vision_flag"], 1);
    let l = layout(&v);
    assert_eq!(l.len(), 28);
    assert_eq!(
        (l[0], l[19], l[22], l[27]),
        ((0, 148), (19, 65), (22, 75), (27, 216))
    );
    assert_eq!(v["checksum"]["value"], 46_179);
    let demo = decoded(&v, 0);
    assert_eq!(demo["ctrl_state"]["major"], 2);
    assert_eq!(demo["control_state"], "landed");
    assert_eq!(demo["battery_pct"], 50);
    assert_eq!(demo["theta_mdeg"], 2974.0);
    assert_eq!(demo["phi_mdeg"], 550.0);
    assert_eq!(demo["psi_mdeg"], 1933.0);
    assert_eq!(demo["altitude_mm"], 0);
    // f32 fields print as their shortest f32 text; compare at f32 precision.
    let f32_of = |x: &Value| x.as_f64().map(|f| f as f32);
    assert_eq!(f32_of(&demo["vx"]), Some(0.0585307739675045_f64 as f32));
    assert_eq!(f32_of(&demo["vy"]), Some(-0.8817979097366333_f64 as f32));
    assert_eq!(demo["vz"], 0.0);
    assert_eq!(demo["frame_index"], 0);
    let time = decoded(&v, 1);
    assert_eq!(time["raw"], 760_148_149);
    assert_eq!(
        (time["seconds"].clone(), time["microseconds"].clone()),
        (362.into(), 979_125.into())
    );
    assert_eq!(time["ms"], 362_979.125);
    assert_eq!(decoded(&v, 2)["vbat_raw_mv"], 11_686);
    let gps = decoded(&v, 27);
    assert_eq!(gps["latitude"], 34.0905016);
    assert_eq!(gps["longitude"], -118.2766877);
    assert_eq!(gps["elevation"], 122.64);
    assert_eq!(gps["hdop"], 1.0);
}

#[test]
fn navdata_2012_and_bootstrap() {
    let v = decode("navdata", "navdata_full_2012.bin");
    assert_eq!(layout(&v)[27], (27, 12));
    assert_eq!(v["options"][27]["name"], "zimmu_3000");
    assert_eq!(v["checksum"]["value"], 36_358);
    let b = decode("navdata", "navdata_bootstrap.bin");
    assert_eq!(b["state"]["hex"], "0x4f800c10");
    assert_eq!(b["state"]["bits"]["navdata_bootstrap"], true);
    assert_eq!(b["sequence"], 1);
    assert_eq!(b["vision_flag"], 0);
    assert!(layout(&b).is_empty());
    assert_eq!(b["checksum"]["value"], 678);
}

#[test]
fn pave_streams_print_every_frame() {
    let v = decode("pave", "video_pave64.bin");
    assert_eq!(v["frame_count"], 20);
    assert_eq!(v["trailing_bytes"], 0);
    assert_eq!(v["errors"].as_array().map(Vec::len), Some(0));
    let frames = v["frames"].as_array().expect("frames");
    let numbers: Vec<u64> = frames
        .iter()
        .filter_map(|f| f["frame_number"].as_u64())
        .collect();
    let mut expected = vec![17368];
    expected.extend(17563..=17581);
    assert_eq!(numbers, expected);
    let types: Vec<u64> = frames
        .iter()
        .filter_map(|f| f["frame_type"].as_u64())
        .collect();
    assert_eq!(
        types,
        [3, 3, 3, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 1, 3]
    );
    let sizes: Vec<u64> = frames
        .iter()
        .take(5)
        .filter_map(|f| f["payload_size"].as_u64())
        .collect();
    assert_eq!(sizes, [2632, 1928, 2679, 18800, 3786]);
    assert_eq!(frames[3]["nal_types"], serde_json::json!([7, 8, 5]));
    assert_eq!(
        (
            frames[3]["header1_size"].clone(),
            frames[3]["header2_size"].clone()
        ),
        (14.into(), 10.into())
    );
    assert_eq!(
        (
            frames[0]["encoded_height"].clone(),
            frames[0]["display_height"].clone()
        ),
        (368.into(), 360.into())
    );
    assert_eq!(frames[0]["stream_id"], 5);
    assert_eq!(frames[1]["offset"], 64 + 2632);

    let v = decode("pave", "video_pave68.bin");
    let frames = v["frames"].as_array().expect("frames");
    let numbers: Vec<u64> = frames
        .iter()
        .filter_map(|f| f["frame_number"].as_u64())
        .collect();
    assert_eq!(numbers, [245401, 245402, 245403, 245404, 245405]);
    assert!(frames.iter().all(|f| f["header_size"] == 68));
    let sizes: Vec<u64> = frames
        .iter()
        .filter_map(|f| f["payload_size"].as_u64())
        .collect();
    assert_eq!(sizes, [10180, 3806, 3338, 3890, 3417]);
}

#[test]
fn a_corrupt_capture_is_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("pursuit-decode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("bad.bin");
    let mut bytes = std::fs::read(fixture("navdata_bootstrap.bin")).expect("fixture");
    bytes[20] ^= 1;
    std::fs::write(&path, &bytes).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(["decode", "navdata"])
        .arg(&path)
        .output()
        .expect("run pursuit");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("checksum mismatch"), "stderr: {stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
