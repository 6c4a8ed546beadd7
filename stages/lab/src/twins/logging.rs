//! The channels a twin logs, named and described as the rig's DAQ writes
//! them (topics from the protocol's `[logging]`; a topic the rig has no
//! sensor for is an error naming it).
use std::collections::BTreeMap;

use springwing_ingest::{RawChannel, RawData};

use super::{err, robobee, series, torque};
use crate::protocol::{Protocol, ProtocolError};

fn encoder_channel(topic: &str, sensor: &str, t: &[u64], cpr: u32, c: Vec<i32>) -> RawChannel {
    RawChannel {
        topic: topic.to_string(),
        metadata: BTreeMap::from([("sensor".to_string(), sensor.to_string())]),
        time_ns: t.to_vec(),
        data: RawData::Encoder {
            counts_per_rev: cpr,
            counts: c,
        },
    }
}

/// A channel of values in `unit`, its sensor described as `what`.
fn scalar_channel(topic: &str, what: &str, unit: &str, t: &[u64], values: &[f32]) -> RawChannel {
    RawChannel {
        topic: topic.to_string(),
        metadata: BTreeMap::from([("sensor".to_string(), what.to_string())]),
        time_ns: t.to_vec(),
        data: RawData::Scalar {
            unit: unit.to_string(),
            values: values.to_vec(),
        },
    }
}

/// The series-elastic rig's motor and wing encoders.
pub(super) fn series_channels(rig: &str, cpr: u32, o: series::Output) -> Vec<RawChannel> {
    let sensor = format!("optical quadrature encoder {} CPR", cpr);
    vec![
        encoder_channel(
            &format!("/{rig}/motor_encoder"),
            &sensor,
            &o.time_ns,
            cpr,
            o.motor_counts,
        ),
        encoder_channel(
            &format!("/{rig}/wing_encoder"),
            &sensor,
            &o.time_ns,
            cpr,
            o.wing_counts,
        ),
    ]
}

/// The RoboBee's displacement sensor, drive voltage and K_r.
pub(super) fn robobee_channels(
    p: &Protocol,
    o: &robobee::BeeOutput,
) -> Result<Vec<RawChannel>, ProtocolError> {
    let mut channels = Vec::new();
    for topic in &p.logging.channels {
        let (v, unit, what) = match topic.rsplit('/').next().unwrap_or("") {
            "displacement_sensor" => (&o.sensor_v, "V", "fibre-optic displacement sensor output"),
            "drive_voltage" => (
                &o.drive_v,
                "V",
                "PZT control signal (amplifier input scaled to output volts)",
            ),
            "kr" => (&o.kr, "1", "interpolation factor K_r"),
            other => {
                return Err(err(
                    p,
                    "logging.channels",
                    format!("this twin cannot log `{other}`"),
                ));
            }
        };
        channels.push(scalar_channel(topic, what, unit, &o.time_ns, v));
    }
    Ok(channels)
}

/// The roboflapper's wing encoder and torque command (with its
/// synchronous and asynchronous parts) and K_r.
pub(super) fn torque_channels(
    p: &Protocol,
    o: &torque::Output,
) -> Result<Vec<RawChannel>, ProtocolError> {
    let mut channels = Vec::new();
    for topic in &p.logging.channels {
        let sensor = topic.rsplit('/').next().unwrap_or("");
        let scalar =
            |v: &[f32], unit: &str, what: &str| scalar_channel(topic, what, unit, &o.time_ns, v);
        channels.push(match sensor {
            "wing_encoder" => encoder_channel(
                topic,
                &format!("optical quadrature encoder {} CPR", o.cpr),
                &o.time_ns,
                o.cpr,
                o.wing_counts.clone(),
            ),
            "torque_command" => scalar(&o.torque_cmd, "N m", "torque command sent to the drive"),
            "torque_sync" => scalar(&o.torque_sync, "N m", "synchronous part of the command"),
            "torque_async" => scalar(
                &o.torque_async,
                "N m",
                "asynchronous (dSA) part of the command",
            ),
            "kr" => scalar(&o.kr, "1", "interpolation factor K_r"),
            other => {
                return Err(err(
                    p,
                    "logging.channels",
                    format!("this twin cannot log `{other}`"),
                ));
            }
        });
    }
    Ok(channels)
}
