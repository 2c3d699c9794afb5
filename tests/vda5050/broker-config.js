// Writes the broker's ACL and the clients' credentials for every vehicle of a catalog's site map:
//   node broker-config.js CATALOG DIR
// DIR/acl: each vehicle (user = its serialNumber) may publish only its own state, connection,
// factsheet and visualization and read only its own order and instantActions; each robot's DApp
// (user master-<robotId>) may publish only that vehicle's order and instantActions and read its
// topics; the observer (user observer) may only read. DIR/credentials.json (mode 0600): user →
// random password; DIR/passwd.plain (0600) the same as user:password lines for mosquitto_passwd.
"use strict";
const fs = require("fs");
const path = require("path");
const crypto = require("crypto");
const { loadSite, topicPrefix } = require("./site");

const [catalogPath, dir] = process.argv.slice(2);
if (!catalogPath || !dir) {
  console.error("usage: node broker-config.js CATALOG DIR");
  process.exit(2);
}
const { site } = loadSite(catalogPath);
const credentials = {};
const acl = ["# written by tests/vda5050/broker-config.js"];
const password = () => crypto.randomBytes(18).toString("base64url");
for (const [robotId, vehicle] of Object.entries(site.vehicles)) {
  const prefix = topicPrefix(vehicle);
  credentials[vehicle.serialNumber] = password();
  acl.push("", `user ${vehicle.serialNumber}`);
  for (const t of ["state", "connection", "factsheet", "visualization"]) acl.push(`topic write ${prefix}/${t}`);
  for (const t of ["order", "instantActions"]) acl.push(`topic read ${prefix}/${t}`);
  credentials[`master-${robotId}`] = password();
  acl.push("", `user master-${robotId}`);
  for (const t of ["order", "instantActions"]) acl.push(`topic write ${prefix}/${t}`);
  acl.push(`topic read ${prefix}/#`);
}
credentials.observer = password();
acl.push("", "user observer", "topic read uagv/#", "");
fs.mkdirSync(dir, { recursive: true });
fs.writeFileSync(path.join(dir, "acl"), acl.join("\n"));
fs.writeFileSync(path.join(dir, "credentials.json"), JSON.stringify(credentials, null, 2), { mode: 0o600 });
fs.writeFileSync(
  path.join(dir, "passwd"),
  Object.entries(credentials).map(([u, p]) => `${u}:${p}`).join("\n") + "\n",
  { mode: 0o600 },
);
