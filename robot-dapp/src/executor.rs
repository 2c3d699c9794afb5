//! Executing a step: [`Simulated`] waits a configured duration per skill; [`Command`] runs a shell
//! command with the step in its environment, the hook for a real robot bridge (a ROS 2 action
//! client, say):
//!
//! | variable | value |
//! |---|---|
//! | `SKILLCHAIN_REQUEST_ID` | the request (job) id |
//! | `SKILLCHAIN_STEP_INDEX` | the step's index, from 0 |
//! | `SKILLCHAIN_STEP_COUNT` | how many steps the plan has |
//! | `SKILLCHAIN_ATTEMPT` | 1 for the first robot given the step, 2 for the next, … |
//! | `SKILLCHAIN_ROBOT_ID`, `SKILLCHAIN_ROBOT_TYPE` | this robot |
//! | `SKILLCHAIN_SKILL` | the skill to perform |
//! | `SKILLCHAIN_PLAN` | the whole plan, `Robot:Skill;…` |
//! | `SKILLCHAIN_DEADLINE` | RFC 3339 time by which the step must be reported |
//! | `SKILLCHAIN_RESUMED` | `1` when a previous run of this step was interrupted (crash, kill): continue or redo it, as the robot can; else `0` |
//! | `SKILLCHAIN_STARTED_AT_MS` | when the first run of this step started (ms since the Unix epoch) |
//!
//! Exit status 0 completes the step with `{"executor":"command", "durationMs", "exitCode",
//! "resumed", "stdoutTail"}` (and `"output"`: the last line of stdout when it is a JSON object);
//! any other status fails it with the status and the tail of stderr as the reason. stdin is
//! empty; the command is killed if the DApp interrupts the step.

use crate::journal::StepOutcome;
use async_trait::async_trait;
use serde_json::json;
use skillchain_api::json::{json_depth, MAX_JSON_DEPTH};
use skillchain_api::planner::MAX_REASON_BYTES;
use skillchain_api::time::Timestamp;
use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::process::Stdio;
use std::time::{Duration, Instant, SystemTime};
use tokio::io::{AsyncRead, AsyncReadExt};

/// A step as an executor gets it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    pub request_id: String,
    pub step_index: usize,
    pub step_count: usize,
    pub attempt: usize,
    pub robot_id: String,
    pub robot_type: String,
    pub skill: String,
    pub plan: String,
    pub deadline: Timestamp,
    /// When the first run of this step started.
    pub started_at: SystemTime,
    /// A previous run was interrupted.
    pub resumed: bool,
}

#[async_trait]
pub trait Executor: Send + Sync {
    /// Performs the step; dropping the future interrupts it.
    async fn execute(&self, step: &Step) -> StepOutcome;
}

/// Parses `1.5s`, `500ms`, `2m`, or a bare number of seconds.
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let (number, scale) = if let Some(n) = t.strip_suffix("ms") {
        (n, 0.001)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1.0)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 60.0)
    } else {
        (t, 1.0)
    };
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && v * scale < 1e9 => {
            Ok(Duration::from_secs_f64(v * scale))
        }
        _ => Err(format!("{text:?} is not a duration (e.g. 2s, 500ms, 1.5m)")),
    }
}

/// `Skill=duration`, as `--duration` takes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkillDuration {
    pub skill: String,
    pub duration: Duration,
}

impl std::str::FromStr for SkillDuration {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let (skill, duration) = text
            .split_once('=')
            .ok_or_else(|| format!("{text:?} is not SKILL=DURATION (e.g. Navigate=2s)"))?;
        let skill = skill.trim();
        if skill.is_empty() {
            return Err(format!("{text:?} names no skill"));
        }
        Ok(SkillDuration {
            skill: skill.to_string(),
            duration: parse_duration(duration)?,
        })
    }
}

/// A simulated robot: each skill takes its configured time. It keeps moving while the DApp is
/// down, so a resumed step waits only what is left of its duration since it first started.
#[derive(Debug, Clone)]
pub struct Simulated {
    per_skill: BTreeMap<String, Duration>,
    default: Duration,
}

impl Simulated {
    pub fn new(durations: &[SkillDuration], default: Duration) -> Self {
        Simulated {
            per_skill: durations
                .iter()
                .map(|d| (d.skill.clone(), d.duration))
                .collect(),
            default,
        }
    }

    pub fn duration(&self, skill: &str) -> Duration {
        self.per_skill.get(skill).copied().unwrap_or(self.default)
    }
}

#[async_trait]
impl Executor for Simulated {
    async fn execute(&self, step: &Step) -> StepOutcome {
        let duration = self.duration(&step.skill);
        let spent = step.started_at.elapsed().unwrap_or_default();
        tokio::time::sleep(duration.saturating_sub(spent)).await;
        StepOutcome::Completed {
            result: json!({
                "executor": "simulated",
                "simulated": true,
                "durationMs": duration.as_millis() as u64,
                "resumed": step.resumed,
            }),
        }
    }
}

/// Bytes of stdout and stderr kept (the tail).
const TAIL_BYTES: usize = 4096;
/// Bytes of the stdout tail put into the result.
const RESULT_STDOUT_BYTES: usize = 1024;

/// Runs `sh -c COMMAND` for each step (module docs).
#[derive(Debug, Clone)]
pub struct Command {
    command: String,
}

impl Command {
    pub fn new(command: impl Into<String>) -> Self {
        Command {
            command: command.into(),
        }
    }
}

/// The last `limit` bytes of a pipe, read to its end.
async fn tail(pipe: Option<impl AsyncRead + Unpin>, limit: usize) -> Vec<u8> {
    let mut kept = Vec::new();
    let Some(mut pipe) = pipe else {
        return kept;
    };
    let mut buf = [0u8; 4096];
    while let Ok(n) = pipe.read(&mut buf).await {
        if n == 0 {
            break;
        }
        kept.extend_from_slice(&buf[..n]);
        if kept.len() > limit {
            kept.drain(..kept.len() - limit);
        }
    }
    kept
}

/// The end of `text`, at most `limit` bytes, cut at a character boundary.
fn last_bytes(text: &str, limit: usize) -> &str {
    let mut start = text.len().saturating_sub(limit);
    while !text.is_char_boundary(start) {
        start += 1;
    }
    &text[start..]
}

#[async_trait]
impl Executor for Command {
    async fn execute(&self, step: &Step) -> StepOutcome {
        let started = Instant::now();
        let started_at_ms = step
            .started_at
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_millis())
            .unwrap_or_default();
        let spawned = tokio::process::Command::new("sh")
            .arg("-c")
            .arg(&self.command)
            .env("SKILLCHAIN_REQUEST_ID", &step.request_id)
            .env("SKILLCHAIN_STEP_INDEX", step.step_index.to_string())
            .env("SKILLCHAIN_STEP_COUNT", step.step_count.to_string())
            .env("SKILLCHAIN_ATTEMPT", step.attempt.to_string())
            .env("SKILLCHAIN_ROBOT_ID", &step.robot_id)
            .env("SKILLCHAIN_ROBOT_TYPE", &step.robot_type)
            .env("SKILLCHAIN_SKILL", &step.skill)
            .env("SKILLCHAIN_PLAN", &step.plan)
            .env("SKILLCHAIN_DEADLINE", step.deadline.to_string())
            .env("SKILLCHAIN_RESUMED", if step.resumed { "1" } else { "0" })
            .env("SKILLCHAIN_STARTED_AT_MS", started_at_ms.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .kill_on_drop(true)
            .spawn();
        let mut child = match spawned {
            Ok(child) => child,
            Err(e) => {
                return StepOutcome::Failed {
                    reason: format!("cannot run `{}`: {e}", self.command),
                }
            }
        };
        let (stdout, stderr) = (child.stdout.take(), child.stderr.take());
        let (stdout, stderr, status) = tokio::join!(
            tail(stdout, TAIL_BYTES),
            tail(stderr, TAIL_BYTES),
            child.wait()
        );
        let stdout = String::from_utf8_lossy(&stdout);
        let stderr = String::from_utf8_lossy(&stderr);
        let status = match status {
            Ok(status) => status,
            Err(e) => {
                return StepOutcome::Failed {
                    reason: format!("`{}` could not be waited for: {e}", self.command),
                }
            }
        };
        if status.success() {
            let mut result = json!({
                "executor": "command",
                "durationMs": started.elapsed().as_millis() as u64,
                "exitCode": 0,
                "resumed": step.resumed,
                "stdoutTail": last_bytes(&stdout, RESULT_STDOUT_BYTES),
            });
            let last_line = stdout.lines().rev().find(|l| !l.trim().is_empty());
            if let Some(output) = last_line
                .and_then(|l| serde_json::from_str::<serde_json::Value>(l).ok())
                .filter(serde_json::Value::is_object)
            {
                // The result nests the output one level deeper; the planner refuses a result
                // nested past the ledger's limit, so an output too deep is left out, said so.
                let depth = json_depth(&output.to_string()) + 1;
                if depth <= MAX_JSON_DEPTH {
                    result["output"] = output;
                } else {
                    result["outputLeftOut"] = format!(
                        "the last line of stdout nests {depth} deep in the result; the ledger takes at most {MAX_JSON_DEPTH}"
                    )
                    .into();
                }
            }
            return StepOutcome::Completed { result };
        }
        let how = match (status.code(), status.signal()) {
            (Some(code), _) => format!("exited with status {code}"),
            (None, Some(signal)) => format!("was killed by signal {signal}"),
            (None, None) => "failed".to_string(),
        };
        let prefix = format!("`{}` {how}", self.command);
        let stderr = stderr.trim();
        let reason = if stderr.is_empty() {
            format!("{prefix} (no stderr output)")
        } else {
            let room = MAX_REASON_BYTES.saturating_sub(prefix.len() + 2);
            format!("{prefix}: {}", last_bytes(stderr, room))
        };
        StepOutcome::Failed {
            reason: last_bytes(&reason, MAX_REASON_BYTES).to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step() -> Step {
        Step {
            request_id: "r1".into(),
            step_index: 1,
            step_count: 3,
            attempt: 1,
            robot_id: "vulcan-1".into(),
            robot_type: "Vulcan".into(),
            skill: "Join".into(),
            plan: "Atlas:Navigate;Vulcan:Join;Iris:Photograph".into(),
            deadline: Timestamp::new(1_781_768_956, 0),
            started_at: SystemTime::now(),
            resumed: false,
        }
    }

    #[test]
    fn durations_and_skill_durations_parse() {
        assert_eq!(parse_duration("2s"), Ok(Duration::from_secs(2)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5m"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_duration("3"), Ok(Duration::from_secs(3)));
        assert!(parse_duration("-1s").is_err());
        assert!(parse_duration("soon")
            .unwrap_err()
            .contains("not a duration"));
        let d: SkillDuration = "Navigate=250ms".parse().unwrap();
        assert_eq!(d.skill, "Navigate");
        assert_eq!(d.duration, Duration::from_millis(250));
        assert!("Navigate"
            .parse::<SkillDuration>()
            .unwrap_err()
            .contains("SKILL=DURATION"));
        assert!("=2s"
            .parse::<SkillDuration>()
            .unwrap_err()
            .contains("no skill"));
        let sim = Simulated::new(&[d], Duration::from_secs(1));
        assert_eq!(sim.duration("Navigate"), Duration::from_millis(250));
        assert_eq!(sim.duration("Grasp"), Duration::from_secs(1));
    }

    #[tokio::test]
    async fn a_resumed_simulated_step_waits_only_what_is_left() {
        let sim = Simulated::new(&[], Duration::from_secs(30));
        let mut s = step();
        s.started_at = SystemTime::now() - Duration::from_secs(60);
        s.resumed = true;
        let outcome = tokio::time::timeout(Duration::from_secs(5), sim.execute(&s))
            .await
            .unwrap();
        let StepOutcome::Completed { result } = outcome else {
            panic!("{outcome:?}")
        };
        assert_eq!(result["simulated"], true);
        assert_eq!(result["durationMs"], 30_000);
        assert_eq!(result["resumed"], true);
    }

    #[tokio::test]
    async fn a_command_sees_the_step_and_its_json_output_is_kept() {
        let cmd = Command::new(
            r#"echo "$SKILLCHAIN_REQUEST_ID $SKILLCHAIN_STEP_INDEX/$SKILLCHAIN_STEP_COUNT $SKILLCHAIN_ATTEMPT $SKILLCHAIN_ROBOT_ID $SKILLCHAIN_ROBOT_TYPE $SKILLCHAIN_SKILL $SKILLCHAIN_RESUMED $SKILLCHAIN_DEADLINE"; echo "$SKILLCHAIN_PLAN"; echo '{"weldSeam":"ok"}'"#,
        );
        let StepOutcome::Completed { result } = cmd.execute(&step()).await else {
            panic!("the command failed")
        };
        let out = result["stdoutTail"].as_str().unwrap();
        assert!(
            out.starts_with("r1 1/3 1 vulcan-1 Vulcan Join 0 2026-"),
            "{out}"
        );
        assert!(
            out.contains("Atlas:Navigate;Vulcan:Join;Iris:Photograph"),
            "{out}"
        );
        assert_eq!(result["output"]["weldSeam"], "ok");
        assert_eq!(result["exitCode"], 0);
    }

    #[tokio::test]
    async fn a_failing_command_reports_its_status_and_stderr_tail() {
        let cmd = Command::new("echo progress; echo 'torch offline' >&2; exit 3");
        let StepOutcome::Failed { reason } = cmd.execute(&step()).await else {
            panic!("the command succeeded")
        };
        assert!(
            reason.contains("exited with status 3: torch offline"),
            "{reason}"
        );
        let noisy = Command::new("yes 'é' | head -c 100000 >&2; exit 1");
        let StepOutcome::Failed { reason } = noisy.execute(&step()).await else {
            panic!("the command succeeded")
        };
        assert!(reason.len() <= MAX_REASON_BYTES, "{}", reason.len());
        assert!(reason.starts_with("`yes"), "{reason}");
        let StepOutcome::Failed { reason } = Command::new("exit 2").execute(&step()).await else {
            panic!("the command succeeded")
        };
        assert!(
            reason.ends_with("exited with status 2 (no stderr output)"),
            "{reason}"
        );
        let StepOutcome::Failed { reason } = Command::new("kill -9 $$").execute(&step()).await
        else {
            panic!("the command succeeded")
        };
        assert!(reason.contains("killed by signal 9"), "{reason}");
    }
}
