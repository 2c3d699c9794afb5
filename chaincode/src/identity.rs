//! Who may call what: the refusals of a caller without the role a rule needs (whose org is a
//! member or a vendor: [`crate::roster`]). The orgs, roles
//! and certificate attributes, and a caller read from its certificate: [`skillchain_api::identity`].

use crate::contract::Outcome;
use crate::refuse;
use skillchain_api::identity::{Caller, Principal, USER, USERS_ADMIN};

/// Refuses unless the caller is `principal`; `action` completes "only a … may …".
pub fn require(caller: &Caller, principal: Principal, action: &str) -> Outcome<()> {
    if caller.is(principal) {
        return Ok(());
    }
    refuse!(
        "caller {} {}; only {} may {action}",
        caller.name(),
        caller.role_text(),
        principal.described()
    )
}

/// Refuses unless the caller is of `org`, the vendor org that owns robot `robot_id`: one
/// vendor's admin and robots never act for another's robots.
pub fn require_owner(caller: &Caller, org: &str, robot_id: &str, action: &str) -> Outcome<()> {
    if caller.msp_id == org {
        return Ok(());
    }
    refuse!(
        "caller {} is not of {org}, the org of robot {robot_id}; only {org}'s admin and robots may {action}",
        caller.name()
    )
}

/// Refuses unless the caller is the requester `(name, msp)` (a user) or an admin of the
/// requester's org: who may cancel a request's job, and approve or reject its plan; `action`
/// completes "may not …".
pub fn require_requester(caller: &Caller, (name, msp): (&str, &str), action: &str) -> Outcome<()> {
    let requester = caller.is(USER) && caller.enrollment_id == name && caller.msp_id == msp;
    let admin = caller.is(USERS_ADMIN) && caller.msp_id == msp;
    if requester || admin {
        return Ok(());
    }
    refuse!(
        "caller {} may not {action}; only its requester {name}@{msp} or an admin of {msp} may",
        caller.name()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::identity::{
        caller_from_certificate, FLEET_MSP, ORACLE, ROLE_ATTRIBUTE, USER, USERS_MSP,
    };

    /// A self-signed certificate made with openssl: CN robot-1, Fabric CA attribute extension
    /// `{"attrs":{"hf.EnrollmentID":"robot-1","skillchain.robot":"atlas-1","skillchain.role":"robot"}}`.
    const ROBOT_CERT: &str = include_str!("../tests/fixtures/robot-cert.pem");
    /// The same kind of certificate without the attribute extension.
    const PLAIN_CERT: &str = include_str!("../tests/fixtures/plain-cert.pem");

    #[test]
    fn reads_enrollment_id_and_fabric_ca_attributes() {
        let caller = caller_from_certificate(FLEET_MSP, ROBOT_CERT.as_bytes()).unwrap();
        assert_eq!(caller.enrollment_id, "robot-1");
        assert_eq!(caller.role(), Some("robot"));
        assert_eq!(caller.robot(), Some("atlas-1"));
        assert!(!caller.is(USER));
    }

    #[test]
    fn a_certificate_without_attributes_has_no_role() {
        let caller = caller_from_certificate(USERS_MSP, PLAIN_CERT.as_bytes()).unwrap();
        assert_eq!(caller.enrollment_id, "carol");
        assert_eq!(caller.role(), None);
        let err = require(&caller, USER, "submit an intent").unwrap_err();
        assert_eq!(
            err.0,
            "caller carol@UsersMSP has no skillchain.role attribute in its certificate; only a user of UsersMSP may submit an intent"
        );
    }

    #[test]
    fn rejects_what_is_not_a_certificate() {
        assert!(caller_from_certificate(USERS_MSP, b"hello")
            .unwrap_err()
            .contains("not PEM"));
    }

    #[test]
    fn a_role_counts_only_with_its_msp() {
        let mut caller = caller_from_certificate(FLEET_MSP, ROBOT_CERT.as_bytes()).unwrap();
        caller
            .attributes
            .insert(ROLE_ATTRIBUTE.into(), "oracle".into());
        let err = require(&caller, ORACLE, "submit a plan").unwrap_err();
        assert_eq!(err.0, "caller robot-1@FleetMSP has role oracle; only an oracle of OracleMSP may submit a plan");
    }
}
