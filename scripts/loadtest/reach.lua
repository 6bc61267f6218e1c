-- wrk script for scripts/loadtest.sh: GET /v1/reach from positions around real catalogue sites
-- (sites.lua, written by the script from the database), deterministic per thread.
-- MALFORMED_PCT (env) of the requests are malformed on purpose and must get 400/422.
-- WIND_MODE=case (default): a random wind case of the script's 24 (w<from>-<kt>) or calm, solved
-- from the glide tables; WIND_MODE=adhoc: a random `wind=FROM/SPEEDkt` (0-359 degrees, 0-25 kt),
-- read off the aircraft's sigma-normalised table; WIND_MODE=profile: a `wind_profile=` of three
-- knots (0, 1000, 2500 m; random directions and speeds 0-25 kt), one of PROFILES (env, default
-- 24) drawn per thread at start, each read off its own glide table once its first query built it.
package.path = debug.getinfo(1, "S").source:match("^@(.-)[^/]*$") .. "?.lua;" .. package.path
local common = require("common")
local sites = dofile(os.getenv("SITES_LUA"))
local malformed_pct = tonumber(os.getenv("MALFORMED_PCT") or "0")
local wind_mode = os.getenv("WIND_MODE") or "case"
local froms = { 0, 45, 90, 135, 180, 225, 270, 315 }
local speeds = { 5, 10, 20 }
local aircraft = os.getenv("AIRCRAFT") or "c182"
local profile_count = tonumber(os.getenv("PROFILES") or "24")
local profiles = {}

local bad = {
  "lat=NaN&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft,
  "lat=95&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft,
  "lat=52&lon=-1.3&heading_deg=0&aircraft=" .. aircraft,
  "lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=b747",
  "lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft .. "&wind=west",
  "lat=52&lon=-1.3&alt_m=inf&heading_deg=0&aircraft=" .. aircraft,
  "lat=52&lon=-1.3&alt_m=1000&heading_deg=720&aircraft=" .. aircraft,
  "lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft .. "&bogus=1",
}

setup = common.setup_from(1)

function init(args)
  -- The same profiles in every thread, then each thread's own query stream.
  math.randomseed(77)
  for i = 1, profile_count do
    local knots = {}
    for _, alt in ipairs({ 0, 1000, 2500 }) do
      table.insert(knots, string.format("%d:%d/%dkt", alt, math.random(0, 359), math.random(0, 25)))
    end
    profiles[i] = table.concat(knots, ",")
  end
  math.randomseed(1000 + id)
  ok, client_err, server_err, other = 0, 0, 0, 0
end

function request()
  if math.random(100) <= malformed_pct then
    return wrk.format("GET", "/v1/reach?" .. bad[math.random(#bad)])
  end
  local lat, lon, elev = common.near_site(sites)
  local alt = elev + 300 + math.random() * 1200
  local wind
  if wind_mode == "adhoc" then
    wind = string.format("wind=%d/%dkt", math.random(0, 359), math.random(0, 25))
  elseif wind_mode == "profile" then
    wind = "wind_profile=" .. profiles[math.random(#profiles)]
  elseif math.random(25) == 1 then
    wind = "wind_case=calm"
  else
    wind = string.format("wind_case=w%d-%d", froms[math.random(#froms)], speeds[math.random(#speeds)])
  end
  return common.reach(lat, lon, alt, aircraft, wind)
end

function response(status, headers, body)
  if status == 200 then ok = ok + 1
  elseif status == 400 or status == 422 then client_err = client_err + 1
  elseif status >= 500 then server_err = server_err + 1
  else other = other + 1 end
end

function done(summary, latency, requests)
  local t = common.totals({ "ok", "client_err", "server_err", "other" })
  common.result(summary, latency, "", "rps", { 50, 90, 99 }, {
    { "ok", t.ok }, { "rejected_4xx", t.client_err }, { "server_5xx", t.server_err },
    { "other", t.other } })
end
