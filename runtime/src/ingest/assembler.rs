//! Three channels' records merged into one three-component stream.
//!
//! A SeedLink station sends each channel in its own records, which arrive
//! one after another and not in step. Every sample gets an index on the
//! station's sample grid, k = round((t − t_origin) · rate), from the first
//! record's start; a merged sample is emitted when all three channels hold
//! its index, oldest first. A channel's record that starts after the index
//! it should continue from is a gap (reported; the merged stream skips the
//! missing indices), one that starts before it repeats samples (dropped).
//! A channel that has delivered nothing for `max_skew_s` while another ran
//! on is missing: the others' samples older than that bound are dropped, so
//! the memory and the wait stay bounded. A record that starts more than the
//! bound before where its channel should continue means the earlier ones
//! were dated wrongly: the channel starts again from it.

use std::collections::VecDeque;

/// One record of one channel, in m/s².
#[derive(Clone, Copy, Debug)]
pub struct ChannelRecord<'a> {
    /// 0 and 1: the station's horizontals; 2: its vertical (up).
    pub channel: usize,
    /// Time of its first sample \[s since 1970\].
    pub start_s: f64,
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Acceleration \[m/s²\].
    pub values: &'a [f64],
}

/// Something the assembler noticed in a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Note {
    /// The channel's record starts `samples` after where it should.
    Gap {
        /// The channel (as [`ChannelRecord::channel`]).
        channel: usize,
        /// Missing samples.
        samples: i64,
    },
    /// The channel's record repeats `samples` already delivered (dropped).
    Duplicate {
        /// The channel.
        channel: usize,
        /// Repeated samples.
        samples: i64,
    },
    /// A rate that is impossible or not the station's first one (the record
    /// is dropped).
    Rate {
        /// The channel.
        channel: usize,
        /// Its rate \[Hz\].
        rate_hz: f64,
    },
    /// A channel index outside 0..3 (the record is dropped).
    Channel(usize),
    /// The channel's record starts more than the skew bound before where
    /// it should continue: its earlier records were dated wrongly (a
    /// record from the future). Its pending samples are let go and it
    /// continues from this record.
    TimeJump {
        /// The channel.
        channel: usize,
        /// How far back \[samples\].
        samples: i64,
    },
}

/// Rates above this are refused as impossible for a strong-motion station
/// \[Hz\].
pub const MAX_RATE_HZ: f64 = 10_000.0;

/// The merging state.
#[derive(Clone, Debug)]
pub struct Assembler {
    max_skew_s: f64,
    rate_hz: Option<f64>,
    origin_s: f64,
    origin_fixed: bool,
    /// Per channel: the index its next record should start at.
    next: [Option<i64>; 3],
    /// Per channel: samples not yet merged, (index, value), ascending.
    queues: [VecDeque<(i64, f64)>; 3],
    /// The first index any channel delivered.
    first: Option<i64>,
}

impl Assembler {
    /// A channel silent for `max_skew_s` while another runs on is missing;
    /// sample index 0 is at `origin_s` \[s since 1970\] (`None`: the first
    /// record's start).
    pub fn new(max_skew_s: f64, origin_s: Option<f64>) -> Self {
        Self {
            max_skew_s,
            rate_hz: None,
            origin_s: origin_s.unwrap_or(0.0),
            origin_fixed: origin_s.is_some(),
            next: [None; 3],
            queues: Default::default(),
            first: None,
        }
    }

    /// The station's rate, once a record fixed it \[Hz\].
    pub fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    /// Takes a record; appends the merged samples it completes to `out` as
    /// (index, [h₁, h₂, up]) and what it noticed to `notes`.
    pub fn push(
        &mut self,
        r: &ChannelRecord<'_>,
        out: &mut Vec<(i64, [f64; 3])>,
        notes: &mut Vec<Note>,
    ) {
        if r.channel >= 3 {
            notes.push(Note::Channel(r.channel));
            return;
        }
        let valid = r.rate_hz.is_finite() && r.rate_hz > 0.0 && r.rate_hz <= MAX_RATE_HZ;
        let rate = match self.rate_hz {
            _ if !valid => None,
            None => {
                self.rate_hz = Some(r.rate_hz);
                if !self.origin_fixed {
                    self.origin_s = r.start_s;
                }
                Some(r.rate_hz)
            }
            Some(rate) => ((r.rate_hz / rate - 1.0).abs() < 1e-9).then_some(rate),
        };
        let Some(rate) = rate else {
            notes.push(Note::Rate {
                channel: r.channel,
                rate_hz: r.rate_hz,
            });
            return;
        };
        if r.values.is_empty() {
            return;
        }
        let first = ((r.start_s - self.origin_s) * rate).round() as i64;
        self.first = Some(self.first.map_or(first, |f| f.min(first)));
        let mut skip = 0;
        let bound = (self.max_skew_s * rate).ceil() as i64;
        if let Some(expected) = self.next[r.channel].filter(|e| first < e - bound) {
            notes.push(Note::TimeJump {
                channel: r.channel,
                samples: expected - first,
            });
            self.queues[r.channel].clear();
            self.next[r.channel] = None;
        }
        if let Some(expected) = self.next[r.channel] {
            if first > expected {
                notes.push(Note::Gap {
                    channel: r.channel,
                    samples: first - expected,
                });
            } else if first < expected {
                let repeated = (expected - first).min(r.values.len() as i64);
                notes.push(Note::Duplicate {
                    channel: r.channel,
                    samples: repeated,
                });
                skip = repeated as usize;
            }
        }
        let queue = &mut self.queues[r.channel];
        for (k, v) in r.values.iter().enumerate().skip(skip) {
            queue.push_back((first + k as i64, *v));
        }
        let end = first + r.values.len() as i64;
        self.next[r.channel] = Some(self.next[r.channel].map_or(end, |n| n.max(end)));
        self.drop_behind_bound(rate);
        self.merge(out);
    }

    /// Channels (bit c for channel c) that have delivered nothing for the
    /// skew bound while another ran on (one that never delivered counts
    /// from the first sample any channel delivered).
    pub fn missing(&self) -> u32 {
        let Some(rate) = self.rate_hz else {
            return 0;
        };
        let lead = self.next.iter().flatten().copied().max().unwrap_or(0);
        let bound = (self.max_skew_s * rate).ceil() as i64;
        let from = self.first.unwrap_or(0);
        (0..3)
            .filter(|&c| self.next[c].unwrap_or(from) < lead - bound)
            .fold(0, |m, c| m | (1 << c))
    }

    fn drop_behind_bound(&mut self, rate: f64) {
        let lead = self.next.iter().flatten().copied().max().unwrap_or(0);
        let oldest = lead - (self.max_skew_s * rate).ceil() as i64;
        for q in &mut self.queues {
            while q.front().is_some_and(|(k, _)| *k < oldest) {
                q.pop_front();
            }
        }
    }

    fn merge(&mut self, out: &mut Vec<(i64, [f64; 3])>) {
        loop {
            let heads = [0, 1, 2].map(|c| self.queues[c].front().map(|(k, _)| *k));
            let [Some(a), Some(b), Some(c)] = heads else {
                return;
            };
            let start = a.max(b).max(c);
            for q in &mut self.queues {
                while q.front().is_some_and(|(k, _)| *k < start) {
                    q.pop_front();
                }
            }
            let fronts = [0, 1, 2].map(|c| self.queues[c].front().copied());
            if let [Some((ka, va)), Some((kb, vb)), Some((kc, vc))] = fronts {
                if ka == start && kb == start && kc == start {
                    out.push((start, [va, vb, vc]));
                    for q in &mut self.queues {
                        q.pop_front();
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(channel: usize, start_s: f64, values: &[f64]) -> ChannelRecord<'_> {
        ChannelRecord {
            channel,
            start_s,
            rate_hz: 100.0,
            values,
        }
    }

    /// Channels arriving out of step merge sample by sample, in order, once
    /// all three hold a sample.
    #[test]
    fn channels_out_of_step_merge_in_order() {
        let mut a = Assembler::new(3.0, None);
        let (mut out, mut notes) = (Vec::new(), Vec::new());
        a.push(&rec(0, 10.0, &[1.0, 2.0, 3.0]), &mut out, &mut notes);
        a.push(&rec(2, 10.01, &[20.0, 30.0, 40.0]), &mut out, &mut notes);
        assert!(out.is_empty());
        a.push(&rec(1, 10.0, &[-1.0, -2.0]), &mut out, &mut notes);
        assert_eq!(out, vec![(1, [2.0, -2.0, 20.0])]);
        a.push(&rec(1, 10.02, &[-3.0, -4.0]), &mut out, &mut notes);
        assert_eq!(out[1], (2, [3.0, -3.0, 30.0]));
        assert_eq!(out.len(), 2);
        assert!(notes.is_empty(), "{notes:?}");
    }

    /// A record starting late is a gap of the missing samples; one starting
    /// early repeats samples, which are dropped.
    #[test]
    fn gaps_and_repeats_are_named() {
        let mut a = Assembler::new(3.0, None);
        let (mut out, mut notes) = (Vec::new(), Vec::new());
        for c in 0..3 {
            a.push(&rec(c, 0.0, &[1.0, 2.0]), &mut out, &mut notes);
        }
        a.push(&rec(0, 0.05, &[5.0]), &mut out, &mut notes);
        a.push(&rec(1, 0.01, &[2.0, 3.0]), &mut out, &mut notes);
        assert_eq!(
            notes,
            vec![
                Note::Gap {
                    channel: 0,
                    samples: 3
                },
                Note::Duplicate {
                    channel: 1,
                    samples: 1
                }
            ]
        );
        assert_eq!(out.iter().map(|(k, _)| *k).collect::<Vec<_>>(), vec![0, 1]);
    }

    /// A record dated an hour ahead (a bad clock) makes the other channels
    /// look behind and lets their pending samples go; the channel's next,
    /// correct record jumps back, is named, and the stream merges again.
    #[test]
    fn a_record_from_the_future_does_not_stall_its_channel() {
        let mut a = Assembler::new(1.0, None);
        let (mut out, mut notes) = (Vec::new(), Vec::new());
        let ones = [1.0; 10];
        for c in 0..3 {
            a.push(&rec(c, 0.0, &ones), &mut out, &mut notes);
        }
        assert_eq!(out.len(), 10);
        a.push(&rec(0, 3600.0, &ones), &mut out, &mut notes);
        for c in 0..3 {
            a.push(&rec(c, 0.1, &ones), &mut out, &mut notes);
        }
        assert!(
            notes.contains(&Note::TimeJump {
                channel: 0,
                samples: 360_000
            }),
            "{notes:?}"
        );
        a.push(&rec(1, 0.2, &ones), &mut out, &mut notes);
        a.push(&rec(2, 0.2, &ones), &mut out, &mut notes);
        a.push(&rec(0, 0.2, &ones), &mut out, &mut notes);
        assert_eq!(out.last().map(|(k, _)| *k), Some(29), "{out:?}");
        assert_eq!(a.missing(), 0);
    }

    /// A silent channel is named once the others are the skew bound ahead,
    /// and their older samples are let go; a wrong rate is refused.
    #[test]
    fn a_silent_channel_is_missing_and_a_wrong_rate_refused() {
        let mut a = Assembler::new(0.5, None);
        let (mut out, mut notes) = (Vec::new(), Vec::new());
        let ones = [1.0; 40];
        a.push(&rec(0, 0.0, &ones), &mut out, &mut notes);
        a.push(&rec(2, 0.0, &ones), &mut out, &mut notes);
        assert_eq!(a.missing(), 0, "not yet the bound after the first sample");
        a.push(&rec(0, 0.4, &ones), &mut out, &mut notes);
        a.push(&rec(2, 0.4, &ones), &mut out, &mut notes);
        assert_eq!(a.missing(), 0b010);
        a.push(&rec(0, 0.8, &ones), &mut out, &mut notes);
        assert_eq!(
            a.missing(),
            0b010,
            "channel 2 40 samples behind: within the bound"
        );
        a.push(&rec(0, 1.2, &ones), &mut out, &mut notes);
        assert_eq!(a.missing(), 0b110, "80 samples behind");
        assert!(a.queues[0].len() <= 51, "{}", a.queues[0].len());
        a.push(
            &ChannelRecord {
                rate_hz: 200.0,
                ..rec(1, 0.0, &ones)
            },
            &mut out,
            &mut notes,
        );
        assert_eq!(
            notes,
            vec![Note::Rate {
                channel: 1,
                rate_hz: 200.0
            }]
        );
        assert!(out.is_empty());
    }
}
