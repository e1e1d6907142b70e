//! miniSEED in: records encoded by the `miniseed-rs` crate (Steim-2, v2 and
//! v3) and by an independent encoder written here from the SEED manual's
//! fixed header and blockette 1000 (INT32, big-endian) decode to the same
//! samples, and a station's metadata turns them into the same ground
//! acceleration; Steim-2 round-trips; gaps, missing channels and unequal
//! rates are named.

use miniseed_rs::{encode, BTime, EncodingFormat, MseedRecord, NanoTime, Samples};
use railquake_runtime::seismic::miniseed::{epoch_seconds, ground, nano_time, records, MseedError};
use railquake_runtime::seismic::station::Station;

/// HNN, HNE at 41 943.04 counts per m/s², HNZ at 419.4304 per cm/s² (the
/// same scale).
const STATION: &str = include_str!("data/station-brg1.toml");

const CHANNELS: [&str; 3] = ["HNN", "HNE", "HNZ"];
const PER_RECORD: usize = 100;

/// 4 s at 100 Hz of counts per channel: an offset and a chirp, so that the
/// Steim differences vary from a few counts to tens of thousands.
fn counts(channel: usize) -> Vec<i32> {
    (0..400)
        .map(|k| {
            let t = k as f64 / 100.0;
            let offset = [-1800.0, 950.0, 40.0][channel];
            (offset + 30_000.0 * (2.0 * std::f64::consts::PI * (1.0 + 2.0 * t) * t).sin()) as i32
        })
        .collect()
}

/// Start of record r: 2024, day 200, 12:00:00 plus r seconds.
fn btime(r: usize) -> BTime {
    BTime {
        year: 2024,
        day: 200,
        hour: 12,
        minute: 0,
        second: r as u8,
        fract: 0,
    }
}

/// The file as the crate writes it, Steim-2 (v2) or Float32 (v3).
fn by_the_crate(v3: bool) -> Vec<u8> {
    let mut out = Vec::new();
    for (c, code) in CHANNELS.iter().enumerate() {
        let data = counts(c);
        for (r, chunk) in data.chunks(PER_RECORD).enumerate() {
            let base = if v3 {
                MseedRecord::new_v3()
            } else {
                MseedRecord::new()
            };
            let samples = if v3 {
                Samples::Float(chunk.iter().map(|v| *v as f32).collect())
            } else {
                Samples::Int(chunk.to_vec())
            };
            let record = base
                .with_nslc("XX", "BRG1", "00", code)
                .with_start_time(NanoTime::from_btime(&btime(r)))
                .with_sample_rate(100.0)
                .with_encoding(if v3 {
                    EncodingFormat::Float32
                } else {
                    EncodingFormat::Steim2
                })
                .with_samples(samples);
            out.extend(encode(&record).unwrap());
        }
    }
    out
}

/// The same file from the SEED manual's layout: a 48-byte fixed header,
/// blockette 1000 at byte 48, INT32 big-endian samples from byte 64, in
/// 512-byte records.
fn by_hand() -> Vec<u8> {
    let mut out = Vec::new();
    let mut sequence = 1;
    for (c, code) in CHANNELS.iter().enumerate() {
        for (r, chunk) in counts(c).chunks(PER_RECORD).enumerate() {
            let mut rec = vec![0u8; 512];
            rec[0..6].copy_from_slice(format!("{sequence:06}").as_bytes());
            sequence += 1;
            rec[6] = b'D';
            rec[7] = b' ';
            rec[8..13].copy_from_slice(b"BRG1 ");
            rec[13..15].copy_from_slice(b"00");
            rec[15..18].copy_from_slice(code.as_bytes());
            rec[18..20].copy_from_slice(b"XX");
            let t = btime(r);
            rec[20..22].copy_from_slice(&t.year.to_be_bytes());
            rec[22..24].copy_from_slice(&t.day.to_be_bytes());
            rec[24] = t.hour;
            rec[25] = t.minute;
            rec[26] = t.second;
            rec[28..30].copy_from_slice(&t.fract.to_be_bytes());
            rec[30..32].copy_from_slice(&(chunk.len() as u16).to_be_bytes());
            rec[32..34].copy_from_slice(&100i16.to_be_bytes());
            rec[34..36].copy_from_slice(&1i16.to_be_bytes());
            rec[39] = 1;
            rec[44..46].copy_from_slice(&64u16.to_be_bytes());
            rec[46..48].copy_from_slice(&48u16.to_be_bytes());
            rec[48..50].copy_from_slice(&1000u16.to_be_bytes());
            rec[52] = 3; // INT32
            rec[53] = 1; // big-endian
            rec[54] = 9; // 2^9 = 512 bytes
            for (k, v) in chunk.iter().enumerate() {
                rec[64 + 4 * k..68 + 4 * k].copy_from_slice(&v.to_be_bytes());
            }
            out.extend(rec);
        }
    }
    out
}

/// Both encoders' files decode to the counts, and the station turns them
/// into counts / sensitivity, the vertical kept upward, from the first
/// common sample on.
#[test]
fn both_encoders_decode_to_the_same_ground_motion() {
    let station = Station::from_toml(STATION, "station.toml").unwrap();
    let scale = 1.0 / 41943.04;
    let files = [by_the_crate(false), by_hand(), by_the_crate(true)];
    let results: Vec<_> = files.iter().map(|f| ground(f, &station).unwrap()).collect();
    for (start, dt, samples) in &results {
        assert_eq!(samples.len(), 400);
        assert!((dt - 0.01).abs() < 1e-15);
        assert!((start - results[0].0).abs() < 1e-9);
        for (k, s) in samples.iter().enumerate() {
            for (c, got) in s.iter().enumerate() {
                let want = f64::from(counts(c)[k]) * scale;
                // Float32 holds these counts (below 2^24) exactly.
                assert!((got - want).abs() < 1e-12, "sample {k} channel {c}");
            }
        }
    }
    // 2024 day 200 is 18 July: 19 922 days after 1970-01-01, at 12:00.
    assert_eq!(results[0].0, (19_922.0 * 86_400.0) + 12.0 * 3600.0);
}

/// Wall times become SEED times and back: 2024 day 200 (18 July)
/// 12:00:01.5 is 19 922 days and 43 201.5 s after 1970, by hand; and a
/// leap day (2024 day 60, 29 February) and the year's last day.
#[test]
fn wall_times_become_seed_times_and_back() {
    let t = nano_time(1_721_304_001_500_000_000);
    assert_eq!(
        (t.year, t.day, t.hour, t.minute, t.second, t.nanosecond),
        (2024, 200, 12, 0, 1, 500_000_000)
    );
    assert_eq!(epoch_seconds(&t), 19_922.0 * 86_400.0 + 43_201.5);
    // 2024-01-01 is day 19 723 after 1970-01-01.
    let leap = nano_time(((19_723 + 59) * 86_400) * 1_000_000_000);
    assert_eq!((leap.year, leap.day), (2024, 60));
    let last = nano_time(((19_723 + 366) * 86_400 - 1) * 1_000_000_000);
    assert_eq!((last.year, last.day, last.hour), (2024, 366, 23));
}

/// Steim-2 keeps every count, from the smallest differences to the
/// largest its 30-bit nibbles hold.
#[test]
fn steim2_round_trips() {
    let data: Vec<i32> = (0..300)
        .map(|k: i32| match k % 3 {
            0 => k,
            1 => -(k * 1000),
            _ => (k * 7919) % 400_000_000,
        })
        .collect();
    let record = MseedRecord::new()
        .with_nslc("XX", "BRG1", "00", "HNZ")
        .with_sample_rate(100.0)
        .with_encoding(EncodingFormat::Steim2)
        .with_record_length(4096)
        .with_samples(Samples::Int(data.clone()));
    let back = records(&encode(&record).unwrap()).unwrap();
    assert_eq!(back[0].samples, Samples::Int(data));
}

/// A missing channel, a gap and a corrupt record are named.
#[test]
fn bad_files_are_named() {
    let station = Station::from_toml(STATION, "station.toml").unwrap();
    let file = by_hand();
    // Without the vertical's records.
    let e = ground(&file[..2 * 4 * 512], &station).unwrap_err();
    assert_eq!(e, MseedError::MissingChannel("HNZ".into()));
    // Without the second second of HNN: a 1 s gap after 100 samples.
    let mut gap = file[..512].to_vec();
    gap.extend_from_slice(&file[1024..]);
    let e = ground(&gap, &station).unwrap_err();
    assert_eq!(
        e,
        MseedError::Gap {
            channel: "HNN".into(),
            at: 100,
            seconds: 1.0
        }
    );
    // A record whose blockette 1000 names an encoding that does not exist.
    let mut bad = file.clone();
    bad[52] = 77;
    let e = ground(&bad, &station).unwrap_err();
    assert!(matches!(e, MseedError::Record { index: 0, .. }), "{e:?}");
}

/// A flipped bit in a Steim-2 difference decodes without complaint from
/// the crate but breaks the record's reverse integration constant, and is
/// named; so are a v3 record whose CRC fails, a header pointing outside its
/// record, a truncated record and counts at the digitiser's full scale.
#[test]
fn a_corrupt_steim_frame_a_truncated_record_and_clipped_counts_are_named() {
    let station = Station::from_toml(STATION, "station.toml").unwrap();
    let file = by_the_crate(false);
    let data = usize::from(u16::from_be_bytes([file[44], file[45]]));
    let mut flipped = file.clone();
    flipped[data + 15] ^= 1;
    let e = ground(&flipped, &station).unwrap_err();
    match &e {
        MseedError::Record { index: 0, message } => {
            assert!(
                message.contains("reverse integration constant"),
                "{message}"
            )
        }
        other => panic!("{other:?}"),
    }
    // A v3 record with one data byte changed fails its CRC-32C.
    let mut v3 = by_the_crate(true);
    let last = v3.len() - 1;
    v3[last] ^= 0x10;
    let e = ground(&v3, &station).unwrap_err();
    assert!(
        matches!(&e, MseedError::Record { message, .. } if message.to_lowercase().contains("crc")),
        "{e:?}"
    );
    // A data offset beyond the record (the crate would slice past it).
    let mut far = file.clone();
    far[44..46].copy_from_slice(&9999u16.to_be_bytes());
    let e = ground(&far, &station).unwrap_err();
    assert!(matches!(&e, MseedError::Record { .. }), "{e:?}");
    let e = ground(&file[..file.len() - 100], &station).unwrap_err();
    assert!(
        matches!(&e, MseedError::Record { message, .. } if message.contains("truncated")),
        "{e:?}"
    );
    // HNN's chirp reaches 30 000 − 1800 counts: over a full scale of 20 000.
    let clipped = STATION.replacen(
        "azimuth_deg = 0.0\ndip_deg = 0.0",
        "azimuth_deg = 0.0\ndip_deg = 0.0\nfull_scale_counts = 20000",
        1,
    );
    let station = Station::from_toml(&clipped, "station.toml").unwrap();
    let e = ground(&file, &station).unwrap_err();
    assert!(
        matches!(&e, MseedError::OverRange { channel, full_scale, .. } if channel == "HNN" && *full_scale == 20000.0),
        "{e:?}"
    );
}
