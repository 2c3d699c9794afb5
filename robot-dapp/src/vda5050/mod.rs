//! Robots that speak VDA 5050 2.0 over MQTT: the DApp is the master control of its robot
//! instance's vehicle, and each step is an order to it.
//!
//! - [`messages`]: the protocol's messages, and the defensive reading of what vehicles send;
//! - [`link`]: the seam to a vehicle, over MQTT ([`link::MqttLink`]);
//! - [`executor`]: a step as an order, followed to FINISHED or FAILED ([`progress`]: how far a
//!   state has brought it);
//! - [`service`]: the vehicle's connection taking the robot out of service on the ledger and back.

pub mod executor;
#[cfg(test)]
mod fake;
pub mod link;
pub mod messages;
pub mod progress;
pub mod service;
