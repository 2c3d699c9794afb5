//! Who may call what: roles come from the caller's certificate (Fabric CA attributes) and are
//! only believed together with the MSP that issued the certificate, so a `user` attribute in a
//! certificate of the fleet's CA does not make its holder a user.

use crate::contract::Outcome;
use crate::ledger::Caller;
use crate::refuse;
use std::collections::BTreeMap;

/// The fleet's org: robots and the fleet admin.
pub const FLEET_MSP: &str = "FleetMSP";
/// The users' org.
pub const USERS_MSP: &str = "UsersMSP";
/// The oracle network's org: oracle node identities and their admin.
pub const ORACLE_MSP: &str = "OracleMSP";
/// The orgs whose members may call the functions open to "any member".
pub const MEMBER_MSPS: [&str; 3] = [FLEET_MSP, USERS_MSP, ORACLE_MSP];

/// Certificate attribute naming the caller's role: `user`, `oracle`, `robot` or `admin`.
pub const ROLE_ATTRIBUTE: &str = "skillchain.role";
/// Certificate attribute naming the robot instance a robot identity speaks for.
pub const ROBOT_ATTRIBUTE: &str = "skillchain.robot";
/// Where Fabric CA puts attributes in an enrollment certificate (JSON `{"attrs":{...}}`).
pub const ATTRIBUTE_EXTENSION_OID: &str = "1.2.3.4.5.6.7.8.1";

/// A role together with the one MSP allowed to hold it for a rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Principal {
    pub role: &'static str,
    pub msp: &'static str,
}

pub const USER: Principal = Principal {
    role: "user",
    msp: USERS_MSP,
};
pub const USERS_ADMIN: Principal = Principal {
    role: "admin",
    msp: USERS_MSP,
};
pub const ORACLE: Principal = Principal {
    role: "oracle",
    msp: ORACLE_MSP,
};
pub const ROBOT: Principal = Principal {
    role: "robot",
    msp: FLEET_MSP,
};
pub const FLEET_ADMIN: Principal = Principal {
    role: "admin",
    msp: FLEET_MSP,
};
/// Registers which oracle identities serve which provider: the org that runs them vouches for them.
pub const ORACLE_ADMIN: Principal = Principal {
    role: "admin",
    msp: ORACLE_MSP,
};

impl Caller {
    pub fn role(&self) -> Option<&str> {
        self.attributes.get(ROLE_ATTRIBUTE).map(String::as_str)
    }

    pub fn robot(&self) -> Option<&str> {
        self.attributes.get(ROBOT_ATTRIBUTE).map(String::as_str)
    }

    /// `alice@UsersMSP`, how messages name a caller.
    pub fn name(&self) -> String {
        format!("{}@{}", self.enrollment_id, self.msp_id)
    }

    pub fn is(&self, principal: Principal) -> bool {
        self.msp_id == principal.msp && self.role() == Some(principal.role)
    }

    fn role_text(&self) -> String {
        match self.role() {
            Some(role) => format!("has role {role}"),
            None => format!("has no {ROLE_ATTRIBUTE} attribute in its certificate"),
        }
    }
}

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

impl Principal {
    /// "a user of UsersMSP", "an oracle of OracleMSP".
    fn described(self) -> String {
        let article = if matches!(self.role, "admin" | "oracle") {
            "an"
        } else {
            "a"
        };
        format!("{article} {} of {}", self.role, self.msp)
    }
}

/// Refuses unless the caller is `first` or `second`.
pub fn require_either(
    caller: &Caller,
    first: Principal,
    second: Principal,
    action: &str,
) -> Outcome<()> {
    if caller.is(first) || caller.is(second) {
        return Ok(());
    }
    refuse!(
        "caller {} {}; only {} or {} may {action}",
        caller.name(),
        caller.role_text(),
        first.described(),
        second.described()
    )
}

/// Refuses callers from outside the three member orgs (e.g. an orderer identity).
pub fn require_member(caller: &Caller) -> Outcome<()> {
    if MEMBER_MSPS.contains(&caller.msp_id.as_str()) {
        return Ok(());
    }
    refuse!(
        "caller {} is not from a member org ({})",
        caller.name(),
        MEMBER_MSPS.join(", ")
    )
}

/// Reads a caller from an X.509 enrollment certificate in PEM, as a Fabric peer hands it over in
/// the creator's `SerializedIdentity`.
pub fn caller_from_certificate(msp_id: &str, pem: &[u8]) -> Result<Caller, String> {
    let (_, pem) = x509_parser::pem::parse_x509_pem(pem)
        .map_err(|e| format!("creator certificate is not PEM: {e}"))?;
    let cert = pem
        .parse_x509()
        .map_err(|e| format!("creator certificate is not X.509: {e}"))?;
    let enrollment_id = cert
        .subject()
        .iter_common_name()
        .next()
        .and_then(|cn| cn.as_str().ok())
        .ok_or("creator certificate has no subject common name")?
        .to_string();
    let mut attributes = BTreeMap::new();
    if let Some(ext) = cert
        .extensions()
        .iter()
        .find(|e| e.oid.to_id_string() == ATTRIBUTE_EXTENSION_OID)
    {
        #[derive(serde::Deserialize)]
        struct Attrs {
            attrs: BTreeMap<String, String>,
        }
        let parsed: Attrs = serde_json::from_slice(ext.value).map_err(|e| {
            format!("creator certificate's attribute extension is not Fabric CA JSON: {e}")
        })?;
        attributes = parsed.attrs;
    }
    Ok(Caller {
        msp_id: msp_id.to_string(),
        enrollment_id,
        attributes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(caller.is(ROBOT));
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
        caller.msp_id = "OrdererMSP".into();
        assert_eq!(
            require_member(&caller).unwrap_err().0,
            "caller robot-1@OrdererMSP is not from a member org (FleetMSP, UsersMSP, OracleMSP)"
        );
    }
}
