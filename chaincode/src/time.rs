//! Transaction time: the client-set timestamp of the proposal, identical on every endorsing peer
//! (never the peer's clock), written in JSON as RFC 3339 UTC text.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A UTC instant with nanosecond precision, as in the transaction's channel header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Timestamp {
    pub seconds: i64,
    pub nanos: u32,
}

impl Timestamp {
    pub fn new(seconds: i64, nanos: u32) -> Self {
        Timestamp {
            seconds: seconds + i64::from(nanos / 1_000_000_000),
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

    /// Whole seconds from `self` to `later` (negative when `later` is earlier), for messages.
    pub fn seconds_until(self, later: Timestamp) -> i64 {
        later.seconds - self.seconds
    }

    /// Parses the RFC 3339 UTC form this type writes (`2026-06-18T07:48:16.5Z`; 0 to 9
    /// fraction digits).
    pub fn parse(text: &str) -> Option<Timestamp> {
        let b = text.as_bytes();
        if b.len() < 20
            || b[4] != b'-'
            || b[7] != b'-'
            || b[10] != b'T'
            || b[13] != b':'
            || b[16] != b':'
        {
            return None;
        }
        let num = |r: std::ops::Range<usize>| -> Option<i64> {
            let s = text.get(r)?;
            s.bytes()
                .all(|c| c.is_ascii_digit())
                .then(|| s.parse().ok())?
        };
        let (year, month, day) = (num(0..4)?, num(5..7)?, num(8..10)?);
        let (hour, minute, second) = (num(11..13)?, num(14..16)?, num(17..19)?);
        if !(1..=12).contains(&month)
            || !(1..=31).contains(&day)
            || hour > 23
            || minute > 59
            || second > 60
        {
            return None;
        }
        let rest = text.get(19..)?.strip_suffix('Z')?;
        let nanos = match rest.strip_prefix('.') {
            None if rest.is_empty() => 0,
            Some(f) if !f.is_empty() && f.len() <= 9 && f.bytes().all(|c| c.is_ascii_digit()) => {
                f.parse::<u32>().ok()? * 10u32.pow(9 - f.len() as u32)
            }
            _ => return None,
        };
        let days = days_from_civil(year, month, day);
        Some(Timestamp::new(
            days * 86_400 + hour * 3600 + minute * 60 + second,
            nanos,
        ))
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
        write!(
            f,
            "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}",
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
    fn sort_keys_sort_like_instants() {
        let a = Timestamp::new(99, 999_999_999);
        let b = Timestamp::new(100, 0);
        assert!(a.sort_key() < b.sort_key());
        assert_eq!(a.plus_seconds(1), Timestamp::new(100, 999_999_999));
    }
}
