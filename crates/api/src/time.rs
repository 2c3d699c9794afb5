//! Transaction time, written in JSON as RFC 3339 UTC text.
//!
//! A transaction has two clocks ([`Clocks`]): the timestamp the client stamped on its proposal,
//! identical on every endorsing peer and the only time a contract writes, and the endorsing
//! peer's own clock, which a contract reads only to refuse. The peer itself accepts stamps up to
//! 15 minutes off its clock (`peer.authentication.timewindow`); the contracts narrow that to a
//! tolerance ([`DEFAULT_CLOCK_TOLERANCE`]) and decide deadlines on both clocks, so that no
//! client's clock can bring a deadline forward or stretch a window:
//! - a stamp outside 1970–9999 or further than the tolerance from the peer's clock is refused;
//! - a deadline has [`passed`](Clocks::passed) only when both clocks are past it;
//! - a window is [`open`](Clocks::open) only while neither clock is past its end.
//!
//! Every `Timestamp` prints and parses back to itself, years past 9999 (or before 0) in the
//! expanded form `+YYYYYY` that ECMAScript also reads, so no stored record can become unreadable
//! for its time.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::time::Duration;

/// How far a proposal's stamp may be from the endorsing peer's clock, unless the chaincode
/// server is told otherwise (`SKILLCHAIN_CLOCK_TOLERANCE_SECONDS`).
pub const DEFAULT_CLOCK_TOLERANCE: Duration = Duration::from_secs(30);
/// The first instant a stamp may carry: 1970-01-01T00:00:00Z.
pub const EARLIEST: Timestamp = Timestamp {
    seconds: 0,
    nanos: 0,
};
/// The last instant a stamp may carry: 9999-12-31T23:59:59.999999999Z.
pub const LATEST: Timestamp = Timestamp {
    seconds: 253_402_300_799,
    nanos: 999_999_999,
};

/// A UTC instant with nanosecond precision, as in the transaction's channel header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Timestamp {
    pub seconds: i64,
    pub nanos: u32,
}

impl Timestamp {
    pub fn new(seconds: i64, nanos: u32) -> Self {
        Timestamp {
            seconds: seconds.saturating_add(i64::from(nanos / 1_000_000_000)),
            nanos: nanos % 1_000_000_000,
        }
    }

    pub fn plus_seconds(self, seconds: u64) -> Timestamp {
        Timestamp {
            seconds: self.seconds.saturating_add(seconds as i64),
            nanos: self.nanos,
        }
    }

    pub fn plus(self, d: std::time::Duration) -> Timestamp {
        Timestamp::new(
            self.seconds.saturating_add(d.as_secs() as i64),
            self.nanos + d.subsec_nanos(),
        )
    }

    /// How long from `self` until `later`; zero when `later` is not after it.
    pub fn duration_until(self, later: Timestamp) -> std::time::Duration {
        let nanos = |t: Timestamp| i128::from(t.seconds) * 1_000_000_000 + i128::from(t.nanos);
        let gap = (nanos(later) - nanos(self)).max(0);
        std::time::Duration::from_nanos(u64::try_from(gap).unwrap_or(u64::MAX))
    }

    /// A clock reading, as a client stamps its proposals (never used by the contracts).
    pub fn from_system_time(t: std::time::SystemTime) -> Timestamp {
        let since = t.duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        Timestamp::new(since.as_secs() as i64, since.subsec_nanos())
    }

    /// Fixed-width text that sorts like the instant, for composite keys (FIFO order).
    pub fn sort_key(self) -> String {
        format!("{:020}.{:09}", self.seconds.max(0), self.nanos)
    }

    /// Fixed-width text that sorts opposite to the instant: a range read of keys made with it
    /// yields the newest first (Fabric reads ranges in ascending order only).
    pub fn newest_first_key(self) -> String {
        format!(
            "{:020}.{:09}",
            i64::MAX - self.seconds.max(0),
            999_999_999 - self.nanos.min(999_999_999)
        )
    }

    /// Whole seconds from `self` to `later` (negative when `later` is earlier), for messages.
    pub fn seconds_until(self, later: Timestamp) -> i64 {
        later.seconds - self.seconds
    }

    /// Parses the form this type writes: RFC 3339 UTC (`2026-06-18T07:48:16.5Z`; 0 to 9
    /// fraction digits), the year as four digits or, outside 0–9999, expanded (`+010000-01-01…`).
    pub fn parse(text: &str) -> Option<Timestamp> {
        let (year, rest) = match text.as_bytes().first()? {
            sign @ (b'+' | b'-') => {
                let digits = text[1..].find('-')?;
                // Six digits at least, as ECMAScript writes them; twelve cover every i64 second.
                if !(6..=12).contains(&digits) {
                    return None;
                }
                let magnitude = digits_value(&text[1..1 + digits])?;
                let year = if *sign == b'-' { -magnitude } else { magnitude };
                if (0..=9999).contains(&year) && *sign == b'+' {
                    return None; // such a year is written with four digits
                }
                (year, &text[1 + digits..])
            }
            _ => (digits_value(text.get(0..4)?)?, text.get(4..)?),
        };
        let b = rest.as_bytes();
        if b.len() < 16
            || b[0] != b'-'
            || b[3] != b'-'
            || b[6] != b'T'
            || b[9] != b':'
            || b[12] != b':'
        {
            return None;
        }
        let num = |r: std::ops::Range<usize>| digits_value(rest.get(r)?);
        let (month, day) = (num(1..3)?, num(4..6)?);
        let (hour, minute, second) = (num(7..9)?, num(10..12)?, num(13..15)?);
        if !(1..=12).contains(&month)
            || !(1..=31).contains(&day)
            || hour > 23
            || minute > 59
            || second > 60
        {
            return None;
        }
        let rest = rest.get(15..)?.strip_suffix('Z')?;
        let nanos = match rest.strip_prefix('.') {
            None if rest.is_empty() => 0,
            Some(f) if !f.is_empty() && f.len() <= 9 && f.bytes().all(|c| c.is_ascii_digit()) => {
                f.parse::<u32>().ok()? * 10u32.pow(9 - f.len() as u32)
            }
            _ => return None,
        };
        let days = i128::from(days_from_civil(year, month, day));
        let seconds = days * 86_400 + i128::from(hour * 3600 + minute * 60 + second);
        Some(Timestamp::new(i64::try_from(seconds).ok()?, nanos))
    }
}

/// The value of a run of ASCII digits (no sign, no spaces).
fn digits_value(s: &str) -> Option<i64> {
    if s.is_empty() || !s.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// The two clocks of one transaction (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Clocks {
    /// The proposal's timestamp, set by the client: what the contracts write.
    pub stamped: Timestamp,
    /// The endorsing peer's clock when the transaction ran: read only to refuse.
    pub peer: Timestamp,
}

impl Clocks {
    /// The clocks of a proposal stamped `stamped` that a peer whose clock reads `peer` runs, or
    /// why the stamp is refused.
    pub fn check(
        stamped: Timestamp,
        peer: Timestamp,
        tolerance: Duration,
    ) -> Result<Clocks, String> {
        if !(EARLIEST..=LATEST).contains(&stamped) {
            return Err(format!(
                "the proposal is stamped {stamped}, outside {EARLIEST} to {LATEST}; set the client's clock right and submit again"
            ));
        }
        let (gap, direction) = if stamped > peer {
            (peer.duration_until(stamped), "ahead of")
        } else {
            (stamped.duration_until(peer), "behind")
        };
        if gap > tolerance {
            return Err(format!(
                "the proposal is stamped {stamped}, {} s {direction} this peer's clock ({peer}); at most {} s are tolerated: set the client's clock right (NTP) and submit again",
                gap.as_secs(),
                tolerance.as_secs()
            ));
        }
        Ok(Clocks { stamped, peer })
    }

    /// Both clocks are past `deadline`: no client can bring it forward.
    pub fn passed(&self, deadline: Timestamp) -> bool {
        self.stamped > deadline && self.peer > deadline
    }

    /// Neither clock is past `end`: no client can stretch the window.
    pub fn open(&self, end: Timestamp) -> bool {
        self.stamped <= end && self.peer <= end
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's algorithm).
fn days_from_civil(year: i64, month: i64, day: i64) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (month + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The date of a day count since 1970-01-01, inverse of [`days_from_civil`].
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

impl fmt::Display for Timestamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (days, secs) = (
            self.seconds.div_euclid(86_400),
            self.seconds.rem_euclid(86_400),
        );
        let (year, month, day) = civil_from_days(days);
        if (0..=9999).contains(&year) {
            write!(f, "{year:04}")?;
        } else {
            write!(f, "{year:+07}")?;
        }
        write!(
            f,
            "-{month:02}-{day:02}T{:02}:{:02}:{:02}",
            secs / 3600,
            secs % 3600 / 60,
            secs % 60
        )?;
        if self.nanos > 0 {
            let fraction = format!("{:09}", self.nanos);
            write!(f, ".{}", fraction.trim_end_matches('0'))?;
        }
        f.write_str("Z")
    }
}

impl Serialize for Timestamp {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Timestamp {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Timestamp::parse(&text).ok_or_else(|| {
            serde::de::Error::custom(format!("{text:?} is not an RFC 3339 UTC time"))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_and_parses_rfc3339() {
        let t = Timestamp::new(1_781_768_896, 123_000_000);
        assert_eq!(t.to_string(), "2026-06-18T07:48:16.123Z");
        assert_eq!(Timestamp::parse("2026-06-18T07:48:16.123Z"), Some(t));
        assert_eq!(Timestamp::new(0, 0).to_string(), "1970-01-01T00:00:00Z");
        assert_eq!(
            Timestamp::new(951_782_400, 5).to_string(),
            "2000-02-29T00:00:00.000000005Z"
        );
        for text in [
            "2026-06-18 07:48:16Z",
            "2026-13-01T00:00:00Z",
            "2026-06-18T07:48:16",
            "2026-06-18T07:48:16.Z",
        ] {
            assert_eq!(Timestamp::parse(text), None, "{text}");
        }
    }

    #[test]
    fn round_trips_every_day_of_a_few_centuries() {
        for days in (-40_000..80_000).step_by(7) {
            let t = Timestamp::new(days * 86_400 + 3_723, 450);
            assert_eq!(Timestamp::parse(&t.to_string()), Some(t));
        }
    }

    #[test]
    fn years_outside_four_digits_print_expanded_and_parse_back() {
        let year_10000 = Timestamp::new(LATEST.seconds + 1, 0);
        assert_eq!(year_10000.to_string(), "+010000-01-01T00:00:00Z");
        assert_eq!(
            Timestamp::parse("+010000-01-01T00:00:00Z"),
            Some(year_10000)
        );
        let year_minus_1 = Timestamp::new(-62_198_755_200, 0);
        assert_eq!(year_minus_1.to_string(), "-000001-01-01T00:00:00Z");
        for text in [
            "+2026-06-18T07:48:16Z",
            "+002026-06-18T07:48:16Z",
            "+9999999999999-01-01T00:00:00Z",
        ] {
            assert_eq!(Timestamp::parse(text), None, "{text}");
        }
    }

    proptest::proptest! {
        /// A record's time can never make it unreadable: every instant prints and parses back.
        #[test]
        fn every_instant_prints_and_parses_back(seconds in proptest::num::i64::ANY, nanos in 0u32..1_000_000_000) {
            let t = Timestamp::new(seconds, nanos);
            proptest::prop_assert_eq!(Timestamp::parse(&t.to_string()), Some(t));
        }

        #[test]
        fn parsing_any_text_never_panics(text in "\\PC{0,40}") {
            let _ = Timestamp::parse(&text);
        }
    }

    #[test]
    fn a_stamp_outside_1970_to_9999_or_the_tolerance_is_refused() {
        let peer = Timestamp::new(1_781_768_896, 0);
        let tolerance = DEFAULT_CLOCK_TOLERANCE;
        assert!(Clocks::check(peer.plus_seconds(30), peer, tolerance).is_ok());
        let ahead = Clocks::check(peer.plus_seconds(14 * 60), peer, tolerance).unwrap_err();
        assert!(
            ahead.contains("840 s ahead of this peer's clock"),
            "{ahead}"
        );
        let behind =
            Clocks::check(Timestamp::new(peer.seconds - 31, 0), peer, tolerance).unwrap_err();
        assert!(behind.contains("31 s behind"), "{behind}");
        let far =
            Clocks::check(Timestamp::new(LATEST.seconds + 1, 0), peer, tolerance).unwrap_err();
        assert!(
            far.contains("outside 1970-01-01T00:00:00Z to 9999-12-31T23:59:59.999999999Z"),
            "{far}"
        );
        assert!(Clocks::check(Timestamp::new(-1, 0), Timestamp::new(-1, 0), tolerance).is_err());
    }

    #[test]
    fn a_deadline_passes_on_both_clocks_and_a_window_closes_on_either() {
        let deadline = Timestamp::new(1_000, 0);
        let clocks = |stamped, peer| Clocks {
            stamped: Timestamp::new(stamped, 0),
            peer: Timestamp::new(peer, 0),
        };
        assert!(clocks(1_001, 1_001).passed(deadline));
        assert!(
            !clocks(1_020, 999).passed(deadline),
            "a stamp ahead does not bring it forward"
        );
        assert!(!clocks(999, 1_020).passed(deadline));
        assert!(clocks(1_000, 1_000).open(deadline));
        assert!(
            !clocks(980, 1_001).open(deadline),
            "a stamp behind does not stretch it"
        );
        assert!(!clocks(1_001, 980).open(deadline));
    }

    #[test]
    fn sort_keys_sort_like_instants() {
        let a = Timestamp::new(99, 999_999_999);
        let b = Timestamp::new(100, 0);
        assert!(a.sort_key() < b.sort_key());
        assert_eq!(a.plus_seconds(1), Timestamp::new(100, 999_999_999));
        assert!(a.newest_first_key() > b.newest_first_key());
        assert_eq!(a.newest_first_key().len(), b.newest_first_key().len());
    }
}
