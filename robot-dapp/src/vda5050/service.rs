//! The vehicle's connection on the ledger: a vehicle whose `connection` goes CONNECTIONBROKEN or
//! OFFLINE (its MQTT last will, or a clean goodbye) is taken out of service
//! (`planner.SetRobotAvailability(robotId, false)`, as the robot itself), so the planner gives
//! its work to the other instances of its type; once it is ONLINE again it is put back. Only
//! changes this DApp sees are acted on: a vehicle first heard ONLINE changes nothing, so a robot
//! the fleet admin took out of service stays out until something breaks and heals.

use crate::vda5050::executor::{online_again, View};
use crate::vda5050::messages::ConnectionState;
use async_trait::async_trait;
use skillchain_api::planner;
use skillchain_client::retry::Attempts;
use skillchain_client::{stopped, Backoff, CallError, FabricClient, Shutdown};
use std::time::Duration;
use tokio::sync::watch;

/// What the connection watch needs of the ledger.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Service {
    In,
    Out,
}

#[async_trait]
pub trait Availability: Send + Sync {
    /// `planner.SetRobotAvailability(robotId, in/out)`, waiting for the commit.
    async fn set(&self, robot_id: &str, service: Service) -> Result<(), CallError>;
}

/// [`Availability`] over the robot's own Gateway connection.
pub struct FabricAvailability {
    pub client: FabricClient,
    pub planner: String,
}

#[async_trait]
impl Availability for FabricAvailability {
    async fn set(&self, robot_id: &str, service: Service) -> Result<(), CallError> {
        let available = if service == Service::In {
            "true"
        } else {
            "false"
        };
        self.client
            .submit(
                &self.planner,
                planner::SET_ROBOT_AVAILABILITY,
                &[robot_id, available],
            )
            .await
            .map(drop)
    }
}

/// The service a connection calls for, given the one this DApp last asked for.
pub fn called_for(connection: Option<ConnectionState>, asked: Option<Service>) -> Option<Service> {
    let wanted = match connection? {
        ConnectionState::Online if asked == Some(Service::Out) => Service::In,
        ConnectionState::Online => return None,
        ConnectionState::Offline | ConnectionState::Connectionbroken => Service::Out,
    };
    (asked != Some(wanted)).then_some(wanted)
}

/// Follows the vehicle's connection until `shutdown`, asking the ledger for each change; a
/// vehicle ONLINE again within `grace` of the DApp's own link being up (a broker restart) is
/// never taken out.
pub async fn follow_connection(
    mut view: watch::Receiver<View>,
    ledger: &dyn Availability,
    robot_id: &str,
    grace: Duration,
    mut shutdown: Shutdown,
) {
    let mut asked = None;
    loop {
        let connection = view.borrow_and_update().connection;
        if let Some(wanted) = called_for(connection, asked) {
            if wanted == Service::Out {
                let healed = tokio::select! {
                    healed = online_again(&mut view, grace) => healed,
                    _ = stopped(&mut shutdown) => return,
                };
                if healed {
                    continue;
                }
            }
            let mut attempts = Attempts::new(5, Backoff::resubmit());
            loop {
                match ledger.set(robot_id, wanted).await {
                    Ok(()) => {
                        tracing::warn!(
                            ?wanted,
                            connection = connection.map(ConnectionState::as_str),
                            "robot service changed on the ledger for its vehicle's connection"
                        );
                        asked = Some(wanted);
                        break;
                    }
                    Err(e) if e.is_refused() => {
                        tracing::error!(error = %e.for_people(), "the planner refused the robot's availability change");
                        asked = Some(wanted);
                        break;
                    }
                    Err(e) => {
                        tracing::warn!(attempt = attempts.number(), error = %e, "availability change failed");
                        if !attempts.again(&e).await {
                            break;
                        }
                    }
                }
            }
        }
        tokio::select! {
            changed = view.changed() => if changed.is_err() { return },
            _ = stopped(&mut shutdown) => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ConnectionState::*;

    #[test]
    fn broken_takes_the_robot_out_and_online_brings_back_only_what_it_took() {
        assert_eq!(called_for(Some(Online), None), None);
        assert_eq!(called_for(Some(Connectionbroken), None), Some(Service::Out));
        assert_eq!(called_for(Some(Offline), Some(Service::Out)), None);
        assert_eq!(
            called_for(Some(Online), Some(Service::Out)),
            Some(Service::In)
        );
        assert_eq!(called_for(Some(Online), Some(Service::In)), None);
        assert_eq!(called_for(None, Some(Service::Out)), None);
    }
}
