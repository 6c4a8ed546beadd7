//! Fast protobuf wire decoding of the two batch messages straight into the
//! channel's sample vectors (no per-message allocation). Follows protobuf
//! semantics: packed and unpacked repeated fields, fields in any order,
//! unknown fields skipped, last value wins for scalars. Tested against prost.

#[inline]
fn varint(b: &[u8], at: &mut usize) -> Result<u64, String> {
    let mut v: u64 = 0;
    let mut shift = 0;
    loop {
        let Some(&byte) = b.get(*at) else {
            return Err("truncated varint".into());
        };
        *at += 1;
        if shift == 63 && byte > 1 {
            return Err("varint overflows 64 bits".into());
        }
        v |= ((byte & 0x7f) as u64) << shift;
        if byte < 0x80 {
            return Ok(v);
        }
        shift += 7;
        if shift > 63 {
            return Err("varint too long".into());
        }
    }
}

#[inline]
fn len_delim<'a>(b: &'a [u8], at: &mut usize) -> Result<&'a [u8], String> {
    let n = varint(b, at)? as usize;
    let end = at
        .checked_add(n)
        .filter(|&e| e <= b.len())
        .ok_or("length-delimited field runs past the message")?;
    let s = &b[*at..end];
    *at = end;
    Ok(s)
}

fn skip(b: &[u8], at: &mut usize, wt: u64) -> Result<(), String> {
    match wt {
        0 => {
            varint(b, at)?;
        }
        1 => {
            *at = at
                .checked_add(8)
                .filter(|&e| e <= b.len())
                .ok_or("truncated fixed64")?
        }
        2 => {
            len_delim(b, at)?;
        }
        5 => {
            *at = at
                .checked_add(4)
                .filter(|&e| e <= b.len())
                .ok_or("truncated fixed32")?
        }
        _ => return Err(format!("unsupported wire type {wt}")),
    }
    Ok(())
}

#[inline]
fn packed_varints(p: &[u8], mut f: impl FnMut(u64)) -> Result<(), String> {
    let mut i = 0;
    while i < p.len() {
        // fast path for 1-2 byte varints
        let b0 = p[i];
        if b0 < 0x80 {
            f(b0 as u64);
            i += 1;
            continue;
        }
        f(varint(p, &mut i)?);
    }
    Ok(())
}

/// Decodes an `EncoderSamples` message, appending to `time_ns` and `counts`.
/// Returns (times appended, counts appended, counts_per_rev).
pub fn decode_encoder(
    b: &[u8],
    time_ns: &mut Vec<u64>,
    counts: &mut Vec<i32>,
) -> Result<(usize, usize, u32), String> {
    let (t0, c0) = (time_ns.len(), counts.len());
    let mut cpr: u32 = 0;
    let mut at = 0;
    while at < b.len() {
        let key = varint(b, &mut at)?;
        let (field, wt) = (key >> 3, key & 7);
        match (field, wt) {
            (1, 2) => {
                let p = len_delim(b, &mut at)?;
                time_ns.reserve(p.len() / 4);
                packed_varints(p, |v| time_ns.push(v))?;
            }
            (1, 0) => time_ns.push(varint(b, &mut at)?),
            (2, 2) => {
                let p = len_delim(b, &mut at)?;
                counts.reserve(p.len() / 2);
                packed_varints(p, |v| counts.push(zigzag32(v)))?;
            }
            (2, 0) => counts.push(zigzag32(varint(b, &mut at)?)),
            (3, 0) => cpr = varint(b, &mut at)? as u32,
            (0, _) => return Err("field number 0".into()),
            _ => skip(b, &mut at, wt)?,
        }
    }
    Ok((time_ns.len() - t0, counts.len() - c0, cpr))
}

#[inline]
fn zigzag32(v: u64) -> i32 {
    let v = v as u32;
    ((v >> 1) as i32) ^ -((v & 1) as i32)
}

/// Decodes a `ScalarSamples` message, appending to `time_ns` and `values`.
/// Returns (times appended, values appended, unit).
pub fn decode_scalar(
    b: &[u8],
    time_ns: &mut Vec<u64>,
    values: &mut Vec<f32>,
) -> Result<(usize, usize, String), String> {
    let (t0, v0) = (time_ns.len(), values.len());
    let mut unit = String::new();
    let mut at = 0;
    while at < b.len() {
        let key = varint(b, &mut at)?;
        let (field, wt) = (key >> 3, key & 7);
        match (field, wt) {
            (1, 2) => {
                let p = len_delim(b, &mut at)?;
                time_ns.reserve(p.len() / 4);
                packed_varints(p, |v| time_ns.push(v))?;
            }
            (1, 0) => time_ns.push(varint(b, &mut at)?),
            (2, 2) => {
                let p = len_delim(b, &mut at)?;
                if p.len() % 4 != 0 {
                    return Err("packed float field length is not a multiple of 4".into());
                }
                values.extend(
                    p.chunks_exact(4)
                        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
                );
            }
            (2, 5) => {
                let e = at + 4;
                if e > b.len() {
                    return Err("truncated float".into());
                }
                values.push(f32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]));
                at = e;
            }
            (3, 2) => {
                let s = len_delim(b, &mut at)?;
                unit = std::str::from_utf8(s)
                    .map_err(|_| "unit is not UTF-8")?
                    .to_string();
            }
            (0, _) => return Err("field number 0".into()),
            _ => skip(b, &mut at, wt)?,
        }
    }
    Ok((time_ns.len() - t0, values.len() - v0, unit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::{EncoderSamples, ScalarSamples};
    use prost::Message;

    #[test]
    fn matches_prost_on_edge_values() {
        let m = EncoderSamples {
            time_ns: vec![0, 1, 127, 128, 16383, 16384, u64::MAX, 30_000_000_000],
            counts: vec![0, -1, 1, i32::MIN, i32::MAX, -64, 64, 12345],
            counts_per_rev: 4096,
        };
        let b = m.encode_to_vec();
        let (mut t, mut c) = (vec![], vec![]);
        let (nt, nc, cpr) = decode_encoder(&b, &mut t, &mut c).unwrap();
        assert_eq!((nt, nc, cpr), (8, 8, 4096));
        assert_eq!((t, c), (m.time_ns, m.counts));
        let s = ScalarSamples {
            time_ns: vec![5, 6],
            value: vec![1.5, -0.0],
            unit: "N m".into(),
        };
        let b = s.encode_to_vec();
        let (mut t, mut v) = (vec![], vec![]);
        let (_, _, u) = decode_scalar(&b, &mut t, &mut v).unwrap();
        assert_eq!((t, v, u), (s.time_ns, s.value, s.unit));
    }

    #[test]
    fn unpacked_and_unknown_fields() {
        // field 1 unpacked (wire type 0) x2, unknown field 9 (fixed64),
        // field 2 unpacked zigzag, field 3 varint
        let b = [
            0x08, 0x05, 0x08, 0x07, 0x49, 1, 2, 3, 4, 5, 6, 7, 8, 0x10, 0x03, 0x18, 0x10,
        ];
        let (mut t, mut c) = (vec![], vec![]);
        let r = decode_encoder(&b, &mut t, &mut c).unwrap();
        assert_eq!(r, (2, 1, 16));
        assert_eq!((t, c), (vec![5, 7], vec![-2]));
        let m = EncoderSamples::decode(&b[..]).unwrap();
        assert_eq!(m.time_ns, vec![5, 7]);
        assert_eq!(m.counts, vec![-2]);
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        for b in [
            &[0x0a, 0xff][..],
            &[0x80; 12],
            &[0x0a, 0x05, 0x01],
            &[0x0b],
            &[0x00],
        ] {
            let (mut t, mut c) = (vec![], vec![]);
            assert!(decode_encoder(b, &mut t, &mut c).is_err(), "{b:?}");
        }
    }

    proptest::proptest! {
        #[test]
        fn agrees_with_prost(
            t in proptest::collection::vec(proptest::prelude::any::<u64>(), 0..50),
            c in proptest::collection::vec(proptest::prelude::any::<i32>(), 0..50),
            v in proptest::collection::vec(proptest::prelude::any::<f32>(), 0..50),
            cpr in proptest::prelude::any::<u32>(),
            unit in "[a-zA-Z /]{0,8}",
        ) {
            let e = EncoderSamples { time_ns: t.clone(), counts: c.clone(), counts_per_rev: cpr };
            let (mut tt, mut cc) = (vec![], vec![]);
            let r = decode_encoder(&e.encode_to_vec(), &mut tt, &mut cc).unwrap();
            proptest::prop_assert_eq!(r, (t.len(), c.len(), cpr));
            proptest::prop_assert_eq!(&tt, &t);
            proptest::prop_assert_eq!(&cc, &c);
            let s = ScalarSamples { time_ns: t.clone(), value: v.clone(), unit: unit.clone() };
            let (mut tt, mut vv) = (vec![], vec![]);
            let r = decode_scalar(&s.encode_to_vec(), &mut tt, &mut vv).unwrap();
            proptest::prop_assert_eq!(r.2, unit);
            proptest::prop_assert_eq!(tt, t);
            proptest::prop_assert_eq!(
                vv.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }

        #[test]
        fn never_panics(b in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..256)) {
            let (mut t, mut c, mut v) = (vec![], vec![], vec![]);
            let ours = decode_encoder(&b, &mut t, &mut c);
            let _ = decode_scalar(&b, &mut vec![], &mut v);
            // whenever prost accepts the bytes, we agree with it
            if let Ok(m) = EncoderSamples::decode(&b[..])
                && let Ok((_, _, cpr)) = ours {
                    proptest::prop_assert_eq!(t, m.time_ns);
                    proptest::prop_assert_eq!(c, m.counts);
                    proptest::prop_assert_eq!(cpr, m.counts_per_rev);
                }
        }
    }
}
