-- wrk script for scripts/tileload.sh: GET colour tiles of c182/calm. TILE_MODE=uncached walks
-- distinct z11 tiles over Europe (a new address per request across all threads, so each is
-- rendered: no tile is asked twice in a run); TILE_MODE=cached cycles through the first 64 of
-- them (rendered once, then served from the tile cache). TILE_ZOOM changes the zoom.
local mode = os.getenv("TILE_MODE") or "uncached"
local z = tonumber(os.getenv("TILE_ZOOM") or "11")
local n = 2 ^ z
local function tile_x(lon) return math.floor((lon + 180) / 360 * n) end
local function tile_y(lat)
  local r = math.rad(lat)
  return math.floor((1 - math.log(math.tan(r) + 1 / math.cos(r)) / math.pi) / 2 * n)
end
-- Europe: 10° W … 30° E, 60° N … 36° N.
local x0, x1, y0, y1 = tile_x(-10), tile_x(30), tile_y(60), tile_y(36)
local width = x1 - x0 + 1

local threads = {}
local counter = 0

function setup(thread)
  thread:set("id", counter)
  counter = counter + 1
  table.insert(threads, thread)
end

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
  local t = { ok = 0, not_found = 0, client_err = 0, server_err = 0, other = 0 }
  for _, th in ipairs(threads) do
    for key, _ in pairs(t) do t[key] = t[key] + (th:get(key) or 0) end
  end
  local secs = summary.duration / 1e6
  io.write(string.format(
    "RESULT mode=%s requests=%d seconds=%.1f tiles_per_s=%.0f p50_ms=%.2f p90_ms=%.2f " ..
    "p99_ms=%.2f max_ms=%.2f ok=%d not_found=%d other_4xx=%d server_5xx=%d socket_errors=%d\n",
    mode, summary.requests, secs, summary.requests / secs,
    latency:percentile(50) / 1000, latency:percentile(90) / 1000, latency:percentile(99) / 1000,
    latency.max / 1000, t.ok, t.not_found, t.client_err, t.server_err,
    summary.errors.connect + summary.errors.read + summary.errors.write + summary.errors.timeout))
end
