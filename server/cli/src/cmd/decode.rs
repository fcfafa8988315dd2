//! `pursuit decode navdata FILE` / `pursuit decode pave FILE`: print an
//! AR.Drone capture as JSON (drone.md §1.2, §1.3) — header, state bits by name,
//! sequence, every option block with its tag, size and decoded fields; every
//! PaVE frame's header fields. A tool for users inspecting captures.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::Context;
use pursuit_drone::protocol::navdata::{self, NavOption, Navdata, OptionValue};
use pursuit_drone::protocol::pave::{nal_types, Deframer, PaveFrame};
use pursuit_lab::eval::report::emit_json;
use serde::Serialize;
use serde_json::{json, Value};

/// Arguments of `pursuit decode`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
    /// Also write the JSON to this file.
    #[arg(long, global = true)]
    json: Option<PathBuf>,
}

#[derive(clap::Subcommand)]
enum What {
    /// One navdata UDP datagram (as captured from port 5554).
    Navdata {
        /// The datagram bytes.
        file: PathBuf,
    },
    /// A PaVE video TCP stream (as captured from port 5555).
    Pave {
        /// The stream bytes.
        file: PathBuf,
    },
}

/// Decode the file and print its JSON.
pub fn run(args: Args) -> anyhow::Result<()> {
    let value = match &args.what {
        What::Navdata { file } => decode_navdata(file)?,
        What::Pave { file } => decode_pave(file)?,
    };
    emit_json(&value, args.json.as_deref())
}

fn decode_navdata(path: &Path) -> anyhow::Result<Value> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let packet = navdata::parse(&bytes)
        .with_context(|| format!("{} is not a valid navdata packet", path.display()))?;
    Ok(navdata_json(path, bytes.len(), &packet))
}

fn navdata_json(path: &Path, len: usize, p: &Navdata) -> Value {
    let bits: serde_json::Map<String, Value> = p
        .state
        .named_bits()
        .into_iter()
        .map(|(name, on)| (name.to_string(), Value::Bool(on)))
        .collect();
    json!({
        "file": path.display().to_string(),
        "bytes": len,
        "header": format!("{:#010x}", navdata::HEADER),
        "state": {
            "raw": p.state.0,
            "hex": format!("{:#010x}", p.state.0),
            "set": p.state.set_bits(),
            "bits": bits,
        },
        "sequence": p.sequence,
        "vision_flag": p.vision_flag,
        "options": p.options.iter().map(option_json).collect::<Vec<_>>(),
        "checksum": { "tag": navdata::CHECKSUM_TAG, "size": navdata::CHECKSUM_SIZE, "value": p.checksum, "verified": true },
    })
}

fn option_json(option: &NavOption) -> Value {
    let mut out = json!({ "tag": option.tag, "name": option.name(), "size": option.size() });
    let decoded = match option.value() {
        Ok(OptionValue::Undecoded) => None,
        Ok(value) => Some(value_json(&value)),
        Err(e) => Some(json!({ "error": e.to_string() })),
    };
    if let (Some(decoded), Some(map)) = (decoded, out.as_object_mut()) {
        map.insert("decoded".into(), decoded);
    }
    out
}

/// The typed fields, plus derived values a reader wants (state names, time in ms).
fn value_json(value: &OptionValue) -> Value {
    let mut out = to_value(value);
    let extra = match value {
        OptionValue::Demo(d) => json!({ "control_state": d.ctrl_state.major_state() }),
        OptionValue::Time(t) => {
            json!({ "seconds": t.seconds(), "microseconds": t.micros(), "ms": t.millis() })
        }
        _ => json!({}),
    };
    if let (Some(map), Value::Object(extra)) = (out.as_object_mut(), extra) {
        map.extend(extra);
    }
    out
}

fn to_value<T: Serialize>(value: &T) -> Value {
    serde_json::to_value(value).unwrap_or_else(|e| json!({ "error": e.to_string() }))
}

fn decode_pave(path: &Path) -> anyhow::Result<Value> {
    let mut file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut deframer = Deframer::default();
    let (mut frames, mut errors, mut pushed) = (Vec::new(), Vec::new(), 0usize);
    let mut chunk = vec![0u8; 1 << 16];
    loop {
        let n = file
            .read(&mut chunk)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if n == 0 {
            break;
        }
        pushed += n;
        deframer.push(&chunk[..n]);
        while let Some(item) = deframer.next_frame() {
            let end = pushed - deframer.buffered();
            match item {
                Ok(frame) => frames.push(frame_json(&frame, end)),
                Err(e) => errors.push(json!({ "before_offset": end, "error": e.to_string() })),
            }
        }
    }
    Ok(json!({
        "file": path.display().to_string(),
        "bytes": pushed,
        "frame_count": frames.len(),
        "frames": frames,
        "errors": errors,
        "garbage_bytes": deframer.garbage_bytes(),
        "trailing_bytes": deframer.buffered(),
    }))
}

fn frame_json(frame: &PaveFrame, end: usize) -> Value {
    let len = usize::from(frame.header.header_size) + frame.payload.len();
    let mut out = json!({
        "offset": end.saturating_sub(len),
        "signature": "PaVE",
        "nal_types": nal_types(&frame.payload),
    });
    if let (Some(map), Value::Object(header)) = (out.as_object_mut(), to_value(&frame.header)) {
        map.extend(header);
    }
    out
}
