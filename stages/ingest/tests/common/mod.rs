//! Shared test fixture.
use std::collections::BTreeMap;

use springwing_ingest::*;

pub fn sample_trial(n: usize) -> RawTrial {
    let mut md = BTreeMap::new();
    md.insert("experiment".into(), "ch1_sweep".into());
    md.insert("trial_id".into(), "K2_I1_a040_f1.70".into());
    md.insert("rig".into(), "roboflapper".into());
    md.insert("source".into(), "twin".into());
    md.insert("twin_seed".into(), "42".into());
    md.insert("k_s".into(), "0.416".into());
    let time_ns: Vec<u64> = (0..n as u64)
        .map(|k| k * 1_000_000 + (k * 7919) % 5000)
        .collect();
    let wing: Vec<i32> = (0..n)
        .map(|k| ((k as f64 * 0.01).sin() * 600.0).round() as i32)
        .collect();
    let torque: Vec<f32> = (0..n).map(|k| (k as f32 * 0.003).cos() * 0.01).collect();
    let mut t = RawTrial {
        metadata: md,
        channels: vec![
            RawChannel {
                topic: "/roboflapper/wing_encoder".into(),
                metadata: BTreeMap::from([("sensor".into(), "US Digital 4096 CPR".into())]),
                time_ns: time_ns.clone(),
                data: RawData::Encoder {
                    counts_per_rev: 4096,
                    counts: wing,
                },
            },
            RawChannel {
                topic: "/roboflapper/motor_torque".into(),
                metadata: BTreeMap::new(),
                time_ns,
                data: RawData::Scalar {
                    unit: "N m".into(),
                    values: torque,
                },
            },
        ],
    };
    t.declare_channels();
    t
}
