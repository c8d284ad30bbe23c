//! Which keys each host's certificate may use, for keys made with
//! per-host certificates (`coordinator keys init DIR --hosts b,c`): the
//! coordinator's router turns on Zenoh's access control, which knows a
//! TLS peer by the common name of its certificate (the host's name).
//!
//! - a host's certificate may publish, subscribe and be sent only under
//!   its own keys: `sketchswarm-hosts/NAME/**` (its hello and plan) and
//!   `sketchswarm/*/host/NAME/**` (its bridge pair's robot traffic), in
//!   any swarm;
//! - the bridges on the coordinator's machine, which reach the router on
//!   plain TCP on the loopback (the only plain listener when there are
//!   keys), may use any key;
//! - anything else is denied (Zenoh's `default_permission: deny`).
//!
//! So a stolen host key acts as that host only: it cannot say another
//! host's hello, hear another host's robots or command them. With one
//! shared host certificate (`keys init DIR` without `--hosts`) there is no
//! name to tell hosts apart and no access control is set.

use super::protocol;
use serde_json::{Value, json};

/// Every kind of message Zenoh's access control filters.
const MESSAGES: [&str; 9] = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
];

/// The key expressions host `name` may use.
pub fn host_keys(name: &str) -> [String; 2] {
    [
        format!("{}/{name}/**", protocol::ROOT),
        format!("{}/*/host/{name}/**", swarm_msgs::names::PREFIX),
    ]
}

/// Zenoh's `access_control` configuration (JSON) for a router whose
/// hosts are `hosts`, each known by its certificate's common name.
pub fn access_control(hosts: &[String]) -> String {
    let rule = |id: &str, keys: Vec<String>| {
        json!({
            "id": id,
            "key_exprs": keys,
            "messages": MESSAGES,
            "flows": ["ingress", "egress"],
            "permission": "allow",
        })
    };
    let mut rules = vec![rule("local", vec!["**".into()])];
    let mut subjects = vec![json!({"id": "local", "link_protocols": ["tcp"]})];
    let mut policies = vec![json!({"rules": ["local"], "subjects": ["local"]})];
    for name in hosts {
        let id = format!("host-{name}");
        rules.push(rule(&id, host_keys(name).to_vec()));
        subjects.push(json!({"id": id, "cert_common_names": [name]}));
        policies.push(json!({"rules": [id], "subjects": [id]}));
    }
    let acl: Value = json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    });
    acl.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_host_is_allowed_its_own_keys_only() {
        let acl: Value = serde_json::from_str(&access_control(&["b".into(), "c".into()])).unwrap();
        assert_eq!(acl["default_permission"], "deny");
        let rule = |id: &str| {
            acl["rules"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["id"] == id)
                .cloned()
                .unwrap()
        };
        assert_eq!(
            rule("host-b")["key_exprs"],
            json!(["sketchswarm-hosts/b/**", "sketchswarm/*/host/b/**"])
        );
        assert_eq!(rule("local")["key_exprs"], json!(["**"]));
        let subject = &acl["subjects"][2];
        assert_eq!(subject["id"], "host-c");
        assert_eq!(subject["cert_common_names"], json!(["c"]));
    }

    /// Zenoh checks the rules, subjects and policies when a router opens
    /// with them (a policy naming an unknown rule fails here). This router
    /// listens nowhere and scouts for no one.
    #[test]
    fn a_router_opens_with_it() {
        use zenoh::Wait;
        let mut cfg = zenoh::Config::default();
        for (k, v) in [
            ("mode", r#""router""#.to_string()),
            ("scouting/multicast/enabled", "false".into()),
            ("scouting/gossip/enabled", "false".into()),
            ("listen/endpoints", "[]".into()),
            ("connect/endpoints", "[]".into()),
            ("access_control", access_control(&["b".into(), "c".into()])),
        ] {
            cfg.insert_json5(k, &v).unwrap();
        }
        let session = zenoh::open(cfg).wait().expect("the router opens");
        session.close().wait().unwrap();
    }
}
