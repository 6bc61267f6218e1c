// Opens the page given as the first argument in headless Chromium (Debian's `chromium`, or
// $CHROMIUM) and prints the page's `window.result` as one JSON line once the page sets it.
// Used by tests/http.rs: a page on another origin loads a TileJSON and a tile of the service.
import puppeteer from 'puppeteer-core';

const [pageUrl] = process.argv.slice(2);
const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage'],
});
try {
  const page = await browser.newPage();
  const messages = [];
  page.on('console', (m) => messages.push(m.text()));
  await page.goto(pageUrl);
  await page.waitForFunction('window.result !== undefined', { timeout: 240000 });
  const result = await page.evaluate(() => window.result);
  console.log(JSON.stringify({ ...result, console: messages }));
} finally {
  await browser.close();
}
