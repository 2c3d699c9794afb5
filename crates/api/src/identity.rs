//! Who a caller is: the orgs, the roles and the certificate attributes SkillChain's identities
//! carry, and a caller read from its enrollment certificate. A role is only believed together
//! with the MSP that issued the certificate, so a `user` attribute in a certificate of the
//! fleet's CA does not make its holder a user (the contracts' `require` refuses it). Which
//! orgs are members at all, and which of them robot vendors, is the ledger's [`crate::roster`].

use std::collections::BTreeMap;

/// The fleet's org: robots and the fleet admin.
pub const FLEET_MSP: &str = "FleetMSP";
/// The users' org.
pub const USERS_MSP: &str = "UsersMSP";
/// The oracle network's org: oracle node identities and their admin.
pub const ORACLE_MSP: &str = "OracleMSP";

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

pub const USER: Principal = Principal::new("user", USERS_MSP);
pub const USERS_ADMIN: Principal = Principal::new("admin", USERS_MSP);
pub const ORACLE: Principal = Principal::new("oracle", ORACLE_MSP);
pub const FLEET_ADMIN: Principal = Principal::new("admin", FLEET_MSP);
/// Registers which oracle identities serve which provider: the org that runs them vouches for them.
pub const ORACLE_ADMIN: Principal = Principal::new("admin", ORACLE_MSP);

impl Principal {
    pub const fn new(role: &'static str, msp: &'static str) -> Principal {
        Principal { role, msp }
    }

    /// "a user of UsersMSP", "an oracle of OracleMSP".
    pub fn described(self) -> String {
        let article = if matches!(self.role, "admin" | "oracle") {
            "an"
        } else {
            "a"
        };
        format!("{article} {} of {}", self.role, self.msp)
    }
}

/// The identity that signed the proposal: its MSP and what its certificate says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller {
    pub msp_id: String,
    /// The enrollment id: the certificate subject's common name.
    pub enrollment_id: String,
    /// Fabric CA attributes from the certificate (`skillchain.role`, `skillchain.robot`, ...).
    pub attributes: BTreeMap<String, String>,
}

impl Caller {
    /// An identity as Fabric CA enrolls SkillChain's: `skillchain.role` and, for robots,
    /// `skillchain.robot` (either left out when `None`).
    pub fn new(
        msp_id: &str,
        enrollment_id: &str,
        role: Option<&str>,
        robot: Option<&str>,
    ) -> Caller {
        let attributes = [(ROLE_ATTRIBUTE, role), (ROBOT_ATTRIBUTE, robot)]
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v.to_string())))
            .collect();
        Caller {
            msp_id: msp_id.into(),
            enrollment_id: enrollment_id.into(),
            attributes,
        }
    }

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

    /// "has role robot", or that it has none: how refusals describe the caller's role.
    pub fn role_text(&self) -> String {
        match self.role() {
            Some(role) => format!("has role {role}"),
            None => format!("has no {ROLE_ATTRIBUTE} attribute in its certificate"),
        }
    }
}

/// Reads a caller from an X.509 enrollment certificate in PEM, as a Fabric peer hands it over in
/// the creator's `SerializedIdentity` (and as a client reads its own).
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
