//! The monitor: subscribes to a bridge's advisories, blocking on a WaitSet,
//! keeps every packet, and reports each change of level, health, legacy
//! trigger, contact loss or fault as one timeline line.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::prelude::*;
use railquake_core::advisory::{Health, Level, Reasons};
use railquake_core::engine::indicator_of;

use crate::payload::{AdvisoryPacket, INDICATORS};
use crate::services::{Names, Receiver, TransportError};

/// "Ok" or "Degraded" for a packet's health byte.
pub fn health_name(health: u8) -> &'static str {
    if health == Health::Ok as u8 {
        "Ok"
    } else {
        "Degraded"
    }
}

/// The reasons as words.
pub fn reason_text(r: Reasons) -> String {
    let words: Vec<&str> = Reasons::NAMED
        .iter()
        .filter(|(flag, _)| r.any(*flag))
        .map(|(_, w)| *w)
        .collect();
    if words.is_empty() {
        "-".into()
    } else {
        words.join(", ")
    }
}

/// One timeline line for a packet: time, level, health, reasons, and the
/// indicator that caused it with its car and wheelset.
pub fn timeline_line(p: &AdvisoryPacket) -> String {
    let mut line = format!(
        "t = {:7.2} s  {:<15} {:<9} {}",
        p.time(),
        p.level().name(),
        health_name(p.health),
        reason_text(p.reasons())
    );
    if let Some(i) = indicator_of(p.reasons(), p.decided_on()) {
        let [car, ws] = p.current_at[i];
        let what = if i == 4 || i == 5 {
            "point"
        } else {
            "wheelset"
        };
        let _ = write!(
            line,
            "  ({} = {:.3}, car {} {what} {})",
            INDICATORS[i],
            p.current[i],
            car + 1,
            ws + 1
        );
    }
    line
}

/// The reasons whose change makes a timeline line by themselves.
const TIMELINE_FLAGS: Reasons = Reasons::LEGACY_PGA
    .union(Reasons::LEGACY_SI)
    .union(Reasons::CONTACT_LOSS)
    .union(Reasons::FAULTS);

/// Receives advisories of `bridge` until `stop` is set, calling `each` with
/// every packet and whether it changed the level, the health, a legacy
/// trigger, contact loss or a fault; `ready`
/// is set once subscribed.
pub fn watch(
    node: &Node<ipc::Service>,
    names: &Names,
    bridge: &str,
    (ready, stop): (&AtomicBool, &AtomicBool),
    mut each: impl FnMut(&AdvisoryPacket, bool),
) -> Result<Vec<AdvisoryPacket>, TransportError> {
    let rx: Receiver<AdvisoryPacket> = Receiver::open(node, &names.advisory(bridge))?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| TransportError {
            what: "waitset".into(),
            detail: format!("{e:?}"),
        })?;
    let _guard = waitset
        .attach_notification(rx.listener())
        .map_err(|e| TransportError {
            what: "attach".into(),
            detail: format!("{e:?}"),
        })?;
    ready.store(true, Ordering::Release);
    let mut all: Vec<AdvisoryPacket> = Vec::new();
    let mut last: Option<(Level, bool, Reasons)> = None;
    loop {
        let stopping = stop.load(Ordering::Relaxed);
        waitset
            .wait_and_process_once_with_timeout(
                |_| CallbackProgression::Continue,
                Duration::from_millis(50),
            )
            .map_err(|e| TransportError {
                what: "wait".into(),
                detail: format!("{e:?}"),
            })?;
        for p in rx.drain()? {
            // Which indicator is worst changes from packet to packet; a
            // timeline line is for a new level or health, a legacy trigger
            // or a fault.
            let key = (
                p.level(),
                p.health != 0,
                p.reasons().intersection(TIMELINE_FLAGS),
            );
            let changed = last != Some(key);
            last = Some(key);
            each(&p, changed);
            all.push(p);
        }
        if stopping {
            return Ok(all);
        }
    }
}

/// The advisories as CSV: time, level, health, reasons, current and peak
/// indicators, legacy PGA and SI, the reactive level, and the prediction
/// (state, recommended action, members, P(exceedance) per action).
pub fn to_csv(packets: &[AdvisoryPacket]) -> String {
    let mut csv = String::from("sequence,t_s,level,health,reasons");
    for n in INDICATORS {
        let _ = write!(csv, ",{n}");
    }
    for n in INDICATORS {
        let _ = write!(csv, ",peak_{n}");
    }
    csv.push_str(",pga_mps2,si_cmps,reactive_level,prediction,predicted,members,p_danger_continue,p_danger_caution,p_danger_service,p_danger_emergency\n");
    for p in packets {
        let _ = write!(
            csv,
            "{},{:.4},{},{},{}",
            p.sequence,
            p.time(),
            p.level().name(),
            health_name(p.health),
            reason_text(p.reasons()).replace(", ", "|")
        );
        for v in p.current.iter().chain(&p.peak) {
            let _ = write!(csv, ",{v:.6e}");
        }
        let reactive = Level::ALL
            .get(usize::from(p.reactive_level))
            .map_or("?", |l| l.name());
        let prediction = ["none", "current", "refused"]
            .get(usize::from(p.prediction))
            .unwrap_or(&"?");
        let predicted = if p.prediction_members > 0 {
            Level::ALL
                .get(usize::from(p.predicted))
                .map_or("?", |l| l.name())
        } else {
            ""
        };
        let _ = writeln!(
            csv,
            ",{:.6e},{:.6e},{reactive},{prediction},{predicted},{},{:.4},{:.4},{:.4},{:.4}",
            p.legacy[0],
            p.legacy[1],
            p.prediction_members,
            p.p_danger[0],
            p.p_danger[1],
            p.p_danger[2],
            p.p_danger[3]
        );
    }
    csv
}
