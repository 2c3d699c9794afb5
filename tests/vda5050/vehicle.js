// One virtual VDA 5050 vehicle: vda-5050-lib's AgvController with a VirtualAgvAdapter that also
// knows the work cells' actions (Join, Cut, Paint, ScanQR, Measure, Photograph, … as the catalog's
// site map names them). Run one process per robot instance, so that killing one breaks exactly
// that vehicle's connection (its MQTT last will says CONNECTIONBROKEN).
//
//   node vehicle.js --catalog FILE --robot ID --broker mqtt://127.0.0.1:PORT --credentials FILE
//                   [--time-lapse N] [--fail ACTION,...] [--without ACTION,...]
//
// --fail: those action types run and then FAIL with an error ("… failed on the vehicle");
// --without: the vehicle does not have those actions (its factsheet, sent on a factsheetRequest,
// lacks them; orders using them are rejected). Prints one line "ready <robotId>" once online.
"use strict";
const fs = require("fs");
const { AgvController, VirtualAgvAdapter } = require("vda-5050-lib");
const { loadSite } = require("./site");

function args(argv) {
  const out = { timeLapse: 1, tickRate: 5, fail: [], without: [] };
  for (let i = 0; i < argv.length; i += 2) {
    const [key, value] = [argv[i], argv[i + 1]];
    if (value === undefined) throw new Error(`${key} needs a value`);
    switch (key) {
      case "--catalog": out.catalog = value; break;
      case "--robot": out.robot = value; break;
      case "--broker": out.broker = value; break;
      case "--credentials": out.credentials = value; break;
      case "--time-lapse": out.timeLapse = Number(value); break;
      // How often the virtual vehicle moves and updates its state (vda-5050-lib's default: 5 a second).
      case "--tick-rate": out.tickRate = Number(value); break;
      case "--fail": out.fail = value.split(",").filter(Boolean); break;
      case "--without": out.without = value.split(",").filter(Boolean); break;
      default: throw new Error(`unknown option ${key}`);
    }
  }
  for (const k of ["catalog", "robot", "broker", "credentials"]) if (!out[k]) throw new Error(`--${k} is required`);
  return out;
}

const opts = args(process.argv.slice(2));
const { site, typeOf } = loadSite(opts.catalog);
const vehicle = site.vehicles[opts.robot];
if (!vehicle) throw new Error(`robot ${opts.robot} has no vehicle in the site map`);
const type = typeOf[opts.robot];
const password = JSON.parse(fs.readFileSync(opts.credentials, "utf8"))[vehicle.serialNumber];
const nodeId = vehicle.home || site.stations[type.name];
const node = site.nodes.find(n => n.id === nodeId);

// The work cells' own action types: those the site map gives this robot type's skills, other
// than the virtual AGV's built-in pick and drop.
const builtIn = new Set(["pick", "drop"]);
const cellActions = Object.entries(site.skills)
  .filter(([key, a]) => key.startsWith(`${type.name}:`) && a.actionType && !builtIn.has(a.actionType))
  .map(([, a]) => a.actionType);

class WorkCellAdapter extends VirtualAgvAdapter {
  get actionDefinitions() {
    const own = cellActions.map(actionType => {
      const fails = opts.fail.includes(actionType);
      return {
        actionType,
        actionScopes: "node",
        actionParameterConstraints: { duration: v => v === undefined || typeof v === "number" },
        transitions: {
          ON_INIT: { next: "RUNNING" },
          ON_CANCEL: {},
          RUNNING: { durationTime: ["duration", 2], next: fails ? "FAILED" : "FINISHED" },
          FINISHED: { resultDescription: () => `${actionType} done at ${nodeId} by ${opts.robot}` },
          FAILED: { errorDescription: () => `${actionType} failed on the vehicle ${opts.robot}` },
        },
      };
    });
    return [...super.actionDefinitions, ...own].filter(d => !opts.without.includes(d.actionType));
  }

  // The virtual adapter reports an empty factsheet; this one lists the actions it has, which the
  // DApp checks against the catalog at start-up.
  attach(context) {
    super.attach(context);
    const agvActions = this.actionDefinitions.map(d => ({
      actionType: d.actionType,
      actionScopes: [].concat(d.actionScopes).map(scope => scope.toUpperCase()),
    }));
    this.controller.updateFactsheet({
      typeSpecification: {
        seriesName: "vda-5050-lib VirtualAgvAdapter",
        agvKinematic: "OMNI",
        agvClass: "CARRIER",
        maxLoadMass: 1,
        localizationTypes: ["NATURAL"],
        navigationTypes: ["AUTONOMOUS"],
      },
      protocolFeatures: { optionalParameters: [], agvActions },
    });
  }
}

const controller = new AgvController(
  { manufacturer: vehicle.manufacturer, serialNumber: vehicle.serialNumber },
  {
    interfaceName: "uagv",
    vdaVersion: "2.0.0",
    transport: {
      brokerUrl: opts.broker,
      username: vehicle.serialNumber,
      password,
      heartbeat: 2,
      reconnectPeriod: 500,
    },
  },
  { agvAdapterType: WorkCellAdapter, publishVisualizationInterval: 0 },
  {
    initialPosition: { mapId: site.mapId, x: node.x, y: node.y, theta: node.theta || 0, lastNodeId: nodeId },
    timeLapse: opts.timeLapse,
    tickRate: opts.tickRate,
  },
);

controller.start().then(
  () => console.log(`ready ${opts.robot}`),
  e => { console.error(`vehicle ${opts.robot}: ${e}`); process.exit(1); },
);
for (const signal of ["SIGTERM", "SIGINT"]) {
  process.on(signal, () => controller.stop().finally(() => process.exit(0)));
}
