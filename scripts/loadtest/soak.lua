-- wrk script for scripts/soak.sh: a mixed, long-running load, deterministic per thread.
-- SITES_LUA (env): query positions {lat, lon, elevation} from the catalogue (written by the script).
-- MALFORMED_PCT (default 10) of the requests are malformed on purpose (bad reach parameters, bad
-- tile addresses, bad JSON bodies, a wrong API key) and must get a 4xx. Of the rest: reach with a
-- wind case of the script's (table solver), reach with an ad-hoc `wind=` (exact solver), colour and
-- Terrarium tiles at z8-z12 around the sites. Every WRITE_EVERY_S seconds (default 3) each thread
-- writes instead, with API_KEY: a site PUT or DELETE within a pool of 8 ids per thread, or a
-- wind-case POST of one of two ids (201 the first time, 409 after), so the catalogue and the wind
-- cases stay bounded and any memory growth is the server's, not the data's.
package.path = debug.getinfo(1, "S").source:match("^@(.-)[^/]*$") .. "?.lua;" .. package.path
local common = require("common")
local sites = dofile(os.getenv("SITES_LUA"))
local malformed_pct = tonumber(os.getenv("MALFORMED_PCT") or "10")
local write_every_s = tonumber(os.getenv("WRITE_EVERY_S") or "3")
local api_key = os.getenv("API_KEY") or "soak"
local aircraft = os.getenv("AIRCRAFT") or "c182"
local cases = { "calm", "w0-10", "w90-10", "w180-20", "w270-20" }
local json = "application/json"

local bad = {
  function() return wrk.format("GET", "/v1/reach?lat=NaN&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft) end,
  function() return wrk.format("GET", "/v1/reach?lat=95&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft) end,
  function() return wrk.format("GET", "/v1/reach?lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=b747") end,
  function() return wrk.format("GET", "/v1/reach?lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=" .. aircraft .. "&wind=west") end,
  function() return wrk.format("GET", "/v1/reach?lat=52&lon=-1.3&alt_m=1000&heading_deg=0&bogus=1&aircraft=" .. aircraft) end,
  function() return wrk.format("GET", "/v1/tiles/" .. aircraft .. "/calm/+5/3/4.png") end,
  function() return wrk.format("GET", "/v1/tiles/" .. aircraft .. "/calm/10/5000/1.png") end,
  function() return wrk.format("GET", "/v1/tiles/" .. aircraft .. "/nope/10/1/1.png") end,
  function() return wrk.format("POST", "/v1/reach/batch", { ["Content-Type"] = json }, "{\"queries\": [") end,
  function()
    return wrk.format("PUT", "/v1/sites/api:soak-bad",
      { ["Content-Type"] = json, ["Authorization"] = "Bearer " .. api_key }, "{\"name\": \"x\"}")
  end,
  function()
    return wrk.format("POST", "/v1/wind-cases",
      { ["Content-Type"] = json, ["Authorization"] = "Bearer wrong-key" }, "{\"id\": \"x\"}")
  end,
}

setup = common.setup_from(1)

function init(args)
  math.randomseed(2000 + id)
  ok, client_err, server_err, writes = 0, 0, 0, 0
  next_write = os.time() + write_every_s
  write_n = 0
end

local function tile()
  local lat, lon = common.near_site(sites)
  local z = math.random(8, 12)
  local x, y = common.tile_xy(lat, lon, z)
  local suffix = ({ ".png", "@2x.png", ".terrarium.png" })[math.random(3)]
  return wrk.format("GET", string.format("/v1/tiles/%s/%s/%d/%d/%d%s",
    aircraft, cases[math.random(#cases)], z, x, y, suffix))
end

local function reach(adhoc)
  local lat, lon, elev = common.near_site(sites)
  local wind
  if adhoc then
    wind = string.format("wind=%d/%dkt", math.random(0, 359), math.random(0, 20))
  else
    wind = "wind_case=" .. cases[math.random(#cases)]
  end
  return common.reach(lat, lon, elev + 300 + math.random() * 1200, aircraft, wind)
end

local function write()
  write_n = write_n + 1
  writes = writes + 1
  local auth = { ["Content-Type"] = json, ["Authorization"] = "Bearer " .. api_key }
  local kind = write_n % 3
  local sid = string.format("api:soak-%d-%d", id, math.random(0, 7))
  if kind == 1 then
    local lat, lon, elev = common.near_site(sites)
    local body = string.format(
      "{\"name\": \"soak\", \"kind\": \"field\", \"ends\": [" ..
      "{\"lat_deg\": %.6f, \"lon_deg\": %.6f, \"elevation_m\": %.0f}, " ..
      "{\"lat_deg\": %.6f, \"lon_deg\": %.6f, \"elevation_m\": %.0f}], \"surface\": \"grass\"}",
      lat, lon, elev, lat + 0.004, lon, elev)
    return wrk.format("PUT", "/v1/sites/" .. sid, auth, body)
  elseif kind == 2 then
    return wrk.format("DELETE", "/v1/sites/" .. sid, auth)
  end
  local from, kt = ({ 45, 225 })[math.random(2)], 15
  local body = string.format(
    "{\"id\": \"soak-%d-%d\", \"description\": \"soak %d/%dkt\", " ..
    "\"knots\": [{\"alt_m\": 0, \"from_deg\": %d, \"speed_mps\": %.3f}]}",
    from, kt, from, kt, from, kt * 1852 / 3600)
  return wrk.format("POST", "/v1/wind-cases", auth, body)
end

function request()
  local now = os.time()
  if now >= next_write then
    next_write = now + write_every_s
    return write()
  end
  local r = math.random(100)
  if r <= malformed_pct then
    return bad[math.random(#bad)]()
  end
  r = math.random(100)
  if r <= 50 then return reach(false) end
  if r <= 65 then return reach(true) end
  return tile()
end

function response(status, headers, body)
  if status < 400 then ok = ok + 1
  elseif status < 500 then client_err = client_err + 1
  else server_err = server_err + 1 end
end

function done(summary, latency, requests)
  local t = common.totals({ "ok", "client_err", "server_err", "writes" })
  common.result(summary, latency, "", "rps", { 50, 99 }, {
    { "ok", t.ok }, { "rejected_4xx", t.client_err }, { "server_5xx", t.server_err },
    { "writes", t.writes } })
end
