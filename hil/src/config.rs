//! Zenoh configuration: one loopback-only default, or the user's own json5 file.
//!
//! The default ([`loopback`]) never leaves 127.0.0.1: multicast scouting is off, gossip scouting
//! is off, and the only endpoints are explicit `tcp/127.0.0.1:<port>` ones. The side that
//! [`Role::Listen`]s runs as a Zenoh router, so the others (which [`Role::Connect`] as clients)
//! reach each other through it in one hop; in tidebench the plant emulator listens and the
//! controller and the bench connect to it. Anything else (two machines, a zenohd router, a
//! board on a serial line) is a Zenoh json5 file the user passes ([`from_file`]); nothing here
//! listens beyond loopback unless that file says so.
//!
//! For a lab network, [`tls_lab`] builds Zenoh's TLS transport with mutual authentication and,
//! on the router, access control by certificate common name (only the controller may put
//! commands, only the plant samples); it needs the `tls` feature to open sessions
//! (docs/lab-network.md). It too stays on `tls/127.0.0.1`; a lab adapts the json5.

use crate::HilError;
use std::path::{Path, PathBuf};

/// Which end of the loopback link a process is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Router listening on `tcp/127.0.0.1:<port>`.
    Listen,
    /// Client connecting to `tcp/127.0.0.1:<port>`.
    Connect,
}

/// The json5 text of the default configuration (see the module docs).
pub fn loopback_json5(role: Role, port: u16) -> String {
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let (mode, listen, connect) = match role {
        Role::Listen => ("router", format!("[\"{endpoint}\"]"), "[]".to_string()),
        Role::Connect => ("client", "[]".to_string(), format!("[\"{endpoint}\"]")),
    };
    format!(
        r#"{{
  mode: "{mode}",
  listen: {{ endpoints: {listen} }},
  connect: {{ endpoints: {connect} }},
  scouting: {{
    multicast: {{ enabled: false }},
    gossip: {{ enabled: false }},
  }},
}}"#
    )
}

/// The default configuration: loopback only, multicast and gossip off.
pub fn loopback(role: Role, port: u16) -> Result<zenoh::Config, HilError> {
    zenoh::Config::from_json5(&loopback_json5(role, port))
        .map_err(|e| HilError::Config(e.to_string()))
}

/// A user's Zenoh configuration file (Zenoh's own json5 format), used as given.
pub fn from_file(path: &Path) -> Result<zenoh::Config, HilError> {
    zenoh::Config::from_file(path).map_err(|e| HilError::Config(format!("{}: {e}", path.display())))
}

/// The configuration a process uses: the user's file if given, else the loopback default.
pub fn choose(file: Option<&Path>, role: Role, port: u16) -> Result<zenoh::Config, HilError> {
    match file {
        Some(p) => from_file(p),
        None => loopback(role, port),
    }
}

/// The certificate files of one process for [`tls_lab`] (PEM files).
#[derive(Clone, Debug)]
pub struct TlsFiles {
    /// The lab's certificate authority: every peer's certificate must chain to it.
    pub root_ca: PathBuf,
    /// This process's certificate (its common name is its identity in the access control).
    pub certificate: PathBuf,
    /// This process's private key.
    pub private_key: PathBuf,
}

/// The certificate common names of the three sides, for the router's access control.
#[derive(Clone, Debug)]
pub struct LabSubjects {
    /// Common name of the controller's certificate: the only subject that may put commands.
    pub controller: String,
    /// Common name of the plant's certificate: the only subject that may put samples and
    /// records.
    pub plant: String,
    /// Common name of the bench's certificate (status, subscriptions, its own token).
    pub bench: String,
}

/// The json5 (here JSON, which json5 reads) of [`tls_lab`].
pub fn tls_lab_json5(
    role: Role,
    port: u16,
    tls: &TlsFiles,
    acl: Option<(&str, &LabSubjects)>,
) -> String {
    let endpoint = format!("tls/127.0.0.1:{port}");
    let path = |p: &Path| p.display().to_string();
    let mut link_tls = serde_json::json!({
        "root_ca_certificate": path(&tls.root_ca),
        "enable_mtls": true,
    });
    let (mode, listen, connect) = match role {
        Role::Listen => {
            link_tls["listen_certificate"] = path(&tls.certificate).into();
            link_tls["listen_private_key"] = path(&tls.private_key).into();
            ("router", vec![endpoint], vec![])
        }
        Role::Connect => {
            link_tls["connect_certificate"] = path(&tls.certificate).into();
            link_tls["connect_private_key"] = path(&tls.private_key).into();
            link_tls["verify_name_on_connect"] = true.into();
            ("client", vec![], vec![endpoint])
        }
    };
    let mut cfg = serde_json::json!({
        "mode": mode,
        "listen": { "endpoints": listen },
        "connect": { "endpoints": connect },
        "scouting": { "multicast": { "enabled": false }, "gossip": { "enabled": false } },
        "transport": { "link": { "tls": link_tls } },
    });
    if let (Role::Listen, Some((prefix, who))) = (role, acl) {
        cfg["access_control"] = lab_acl(prefix, who);
    }
    serde_json::to_string_pretty(&cfg).unwrap_or_default()
}

/// The router's access control: default deny; the controller alone may put commands, the plant
/// alone samples and records; all three may put status, declare subscribers and read what is
/// under `prefix`, and each may hold only its own liveliness token. A session whose certificate
/// names none of them may do nothing at all.
fn lab_acl(prefix: &str, who: &LabSubjects) -> serde_json::Value {
    let p = prefix.trim_end_matches('/');
    let rule = |id: &str, messages: &[&str], flows: &[&str], keys: &[String]| {
        serde_json::json!({
            "id": id, "messages": messages, "flows": flows, "permission": "allow",
            "key_exprs": keys,
        })
    };
    let k = |c: &str| format!("{p}/{c}");
    let shared = ["shared-puts", "deliver", "declare", "tokens-out"];
    let policy = |own: &[&str], subject: &str| {
        let mut rules: Vec<&str> = own.to_vec();
        rules.extend(shared);
        serde_json::json!({ "rules": rules, "subjects": [subject] })
    };
    serde_json::json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": [
            rule("command-from-controller", &["put"], &["ingress"], &[k(wire::CHANNEL_COMMAND)]),
            rule("sample-from-plant", &["put"], &["ingress"], &[k(wire::CHANNEL_SAMPLE), k("record")]),
            rule("shared-puts", &["put"], &["ingress"], &[k(wire::CHANNEL_STATUS), k("latency/**")]),
            rule("deliver", &["put"], &["egress"], &[k("**")]),
            rule(
                "declare",
                &["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query", "reply"],
                &["ingress", "egress"],
                &[k("**")],
            ),
            rule("tokens-out", &["liveliness_token"], &["egress"], &[k("**")]),
            rule("token-controller", &["liveliness_token"], &["ingress"], &[k("alive/controller")]),
            rule("token-plant", &["liveliness_token"], &["ingress"], &[k("alive/plant")]),
            rule("token-bench", &["liveliness_token"], &["ingress"], &[k("alive/bench")]),
        ],
        "subjects": [
            { "id": "controller", "cert_common_names": [who.controller] },
            { "id": "plant", "cert_common_names": [who.plant] },
            { "id": "bench", "cert_common_names": [who.bench] },
        ],
        "policies": [
            policy(&["command-from-controller", "token-controller"], "controller"),
            policy(&["sample-from-plant", "token-plant"], "plant"),
            policy(&["token-bench"], "bench"),
        ],
    })
}

/// A lab-network configuration (docs/lab-network.md): Zenoh's TLS transport with mutual
/// authentication (every side presents a certificate signed by the lab's CA) on
/// `tls/127.0.0.1:<port>` only, multicast and gossip scouting off. The listening side is the
/// router; with `acl = Some((prefix, subjects))` it enforces [`LabSubjects`]' access control on
/// the keys under `prefix`. A lab adapts the endpoint address in the json5 of
/// docs/lab-network.md; this builder itself never leaves loopback.
pub fn tls_lab(
    role: Role,
    port: u16,
    tls: &TlsFiles,
    acl: Option<(&str, &LabSubjects)>,
) -> Result<zenoh::Config, HilError> {
    zenoh::Config::from_json5(&tls_lab_json5(role, port, tls, acl))
        .map_err(|e| HilError::Config(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json(c: &zenoh::Config, key: &str) -> serde_json::Value {
        serde_json::from_str(&c.get_json(key).unwrap()).unwrap()
    }

    #[test]
    fn the_default_stays_on_loopback() {
        for role in [Role::Listen, Role::Connect] {
            let c = loopback(role, 7447).unwrap();
            assert_eq!(
                json(&c, "scouting/multicast/enabled"),
                serde_json::json!(false)
            );
            assert_eq!(
                json(&c, "scouting/gossip/enabled"),
                serde_json::json!(false)
            );
            let mut endpoints = Vec::new();
            for key in ["listen/endpoints", "connect/endpoints"] {
                // Endpoints may be a list or a per-mode map of lists.
                let v = json(&c, key);
                let mut stack = vec![v];
                while let Some(v) = stack.pop() {
                    match v {
                        serde_json::Value::String(s) => endpoints.push(s),
                        serde_json::Value::Array(a) => stack.extend(a),
                        serde_json::Value::Object(m) => stack.extend(m.into_iter().map(|x| x.1)),
                        _ => {}
                    }
                }
            }
            assert_eq!(endpoints, vec!["tcp/127.0.0.1:7447".to_string()]);
            for e in &endpoints {
                assert!(e.starts_with("tcp/127.0.0.1:"), "{e} leaves loopback");
            }
        }
    }

    #[test]
    fn a_bad_user_file_is_a_config_error() {
        let dir = std::env::temp_dir().join(format!("hil-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.json5");
        std::fs::write(&p, "{ mode: 42 }").unwrap();
        assert!(matches!(from_file(&p), Err(HilError::Config(_))));
    }
}
