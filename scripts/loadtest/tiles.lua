-- wrk script for scripts/tileload.sh: GET colour tiles of c182/calm. TILE_MODE=uncached walks
-- distinct z11 tiles over Europe (a new address per request across all threads, so each is
-- rendered: no tile is asked twice in a run); TILE_MODE=cached cycles through the first 64 of
-- them (rendered once, then served from the tile cache). TILE_ZOOM changes the zoom.
package.path = debug.getinfo(1, "S").source:match("^@(.-)[^/]*$") .. "?.lua;" .. package.path
local common = require("common")
local mode = os.getenv("TILE_MODE") or "uncached"
local z = tonumber(os.getenv("TILE_ZOOM") or "11")
-- Europe: 10° W … 30° E, 60° N … 36° N.
local x0, y0 = common.tile_xy(60, -10, z)
local x1, y1 = common.tile_xy(36, 30, z)
local width = x1 - x0 + 1

setup = common.setup_from(0)

function init(args)
  -- Each thread has its own interpreter: the thread count comes from the environment.
  k = id
  stride = tonumber(os.getenv("TILE_STRIDE") or "1")
  ok, not_found, client_err, server_err, other = 0, 0, 0, 0, 0
end

function request()
  local i
  if mode == "cached" then i = k % 64 else i = k end
  k = k + stride
  local x = x0 + i % width
  local y = y0 + math.floor(i / width) % (y1 - y0 + 1)
  return wrk.format("GET", string.format("/v1/tiles/c182/calm/%d/%d/%d.png", z, x, y))
end

function response(status, headers, body)
  if status == 200 or status == 304 then ok = ok + 1
  elseif status == 404 then not_found = not_found + 1
  elseif status >= 400 and status < 500 then client_err = client_err + 1
  elseif status >= 500 then server_err = server_err + 1
  else other = other + 1 end
end

function done(summary, latency, requests)
  local t = common.totals({ "ok", "not_found", "client_err", "server_err", "other" })
  common.result(summary, latency, "mode=" .. mode .. " ", "tiles_per_s", { 50, 90, 99 }, {
    { "ok", t.ok }, { "not_found", t.not_found }, { "other_4xx", t.client_err },
    { "server_5xx", t.server_err } })
end
