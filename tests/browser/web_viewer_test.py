"""The web viewer (web/, server/web_http.cc) in a real browser: Debian's chromium, headless,
driven by chromedriver through python3-selenium, against a real motiondbd (tokens on, the web
address on a loopback port) loaded with the corpus. Checks every page against the gRPC API as
the motiondb CLI sees it, times a 10,000-frame 60-joint clip page, and keeps its screenshots
in <build>/browser-screenshots.

Fails (does not skip) when chromium, chromedriver or selenium is missing: the viewer's tests
are part of the default suite. Skips (77) only when the corpus is absent."""
import base64
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import daemon  # noqa: E402  (tests/python/daemon.py)

FAILURES = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        FAILURES.append(what)
    return cond


def require_tools():
    missing = []
    for tool in ("chromium", "chromedriver"):
        if not shutil.which(tool):
            missing.append(tool)
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        print("FAIL  missing " + ", ".join(missing) + " (scripts/install-deps.sh installs them)")
        sys.exit(1)


def write_long_clip(path, joints=60, frames=10000, frame_time=1 / 60):
    """A synthetic 60-joint skeleton (a root and five chains) moving smoothly for 10,000 frames."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    chains, per = 5, (joints - 1) // 5
    directions = [(0, 1, 0), (1, 0, 0), (-1, 0, 0), (0.3, -1, 0), (-0.3, -1, 0)]
    for c in range(chains):
        d = directions[c]
        for k in range(per):
            ind = "  " * (k + 1)
            lines += [ind + "JOINT c%d_j%d" % (c, k), ind + "{",
                      ind + "  OFFSET %.3f %.3f %.3f" % (d[0] * 6, d[1] * 6, d[2] * 6),
                      ind + "  CHANNELS 3 Zrotation Xrotation Yrotation"]
        ind = "  " * (per + 1)
        lines += [ind + "End Site", ind + "{", ind + "  OFFSET 0 3 0", ind + "}"]
        for k in reversed(range(per)):
            lines.append("  " * (k + 1) + "}")
    lines += ["}", "MOTION", "Frames: %d" % frames, "Frame Time: %.7f" % frame_time]
    n = chains * per
    for f in range(frames):
        t = f * frame_time
        row = [20 * math.sin(0.5 * t), 90 + 2 * math.sin(3 * t), 30 * t % 400,
               5 * math.sin(t), 3 * math.sin(1.3 * t), 40 * math.sin(0.2 * t)]
        for j in range(n):
            row += [25 * math.sin(2.1 * t + j * 0.37), 15 * math.sin(1.7 * t + j * 0.11),
                    10 * math.sin(0.9 * t + j)]
        lines.append(" ".join("%.3f" % v for v in row))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_tilted_clip(path, other, frames=60, frame_time=1 / 30):
    """A root tilted 30 degrees about x with the moving Hips under it; other=True: another take
    whose Hips stands elsewhere (x and z +500, y +20 in the tilted frame)."""
    lines = ["HIERARCHY", "ROOT Base", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
             "  JOINT Hips", "  {", "    OFFSET 0 0 0",
             "    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
             "    JOINT Spine", "    {", "      OFFSET 0 10 0",
             "      CHANNELS 3 Zrotation Xrotation Yrotation",
             "      End Site", "      {", "        OFFSET 0 8 0", "      }", "    }", "  }", "}",
             "MOTION", "Frames: %d" % frames, "Frame Time: %.7f" % frame_time]
    for f in range(frames):
        x, y, z = 2.0 * f, 90 + 3 * math.sin(0.3 * f), 1.5 * f
        if other:
            x, y, z = x + 500, y + 20, z + 500
        row = [0, 0, 0, 0, 30, 0, x, y, z, 5 * math.sin(0.2 * f), 0, 10 * math.sin(0.1 * f),
               20 * math.sin(0.25 * f + (2 if other else 0)), 5, 0]
        lines.append(" ".join("%.4f" % v for v in row))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def get_poses(base, token, request):
    """GetPoses over the web address, as the page calls it: (meta, float32 positions)."""
    import array
    import urllib.request
    req = urllib.request.Request(base + "api/v1/GetPoses", data=json.dumps(request).encode(),
                                 headers={"Content-Type": "application/json",
                                          "Authorization": "Bearer " + token})
    body = urllib.request.urlopen(req, timeout=60).read()
    n = int.from_bytes(body[:4], "little")
    positions = array.array("f")
    positions.frombytes(body[4 + n:])
    return json.loads(body[4:4 + n]), list(positions)


class Cli:
    def __init__(self, bin_dir, address, token):
        self.exe = os.path.join(bin_dir, "motiondb")
        self.address = address
        self.token = token

    def run(self, *args, check_rc=True):
        env = dict(os.environ, MOTIONDB_TOKEN=self.token)
        p = subprocess.run([self.exe, "--server", self.address, "--json"] + list(args),
                           capture_output=True, text=True, env=env, timeout=600)
        if check_rc and p.returncode != 0:
            raise RuntimeError("motiondb %s: %s" % (" ".join(args), p.stderr))
        return p.stdout

    def json(self, *args):
        return json.loads(self.run(*args))

    def clips(self, *args):
        # Every matching clip (list prints one page unless told --all).
        return self.json("list", "--all", *args)["clips"]


def main():
    require_tools()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    env = daemon.environment()
    corpus = env["corpus"]
    if not os.path.isdir(corpus):
        print("SKIP  the corpus is absent (%s)" % corpus)
        return 77
    build_dir = os.path.dirname(env["bin_dir"])
    shots = os.path.join(build_dir, "browser-screenshots")
    os.makedirs(shots, exist_ok=True)
    work = tempfile.mkdtemp(prefix="motiondb-browser-")

    # Tokens for the three roles, made by the daemon's own command.
    tokens, entries = {}, []
    for role in ("admin", "write", "read"):
        out = subprocess.run([os.path.join(env["bin_dir"], "motiondbd"), "token", "new", "--name",
                              "web-" + role, "--role", role, "--json"],
                             capture_output=True, text=True, check=True).stdout
        made = json.loads(out)
        tokens[role] = made["secret"]
        entries.append(made["entry"])
    tokens_file = os.path.join(work, "tokens.json")
    with open(tokens_file, "w") as f:
        json.dump({"tokens": entries}, f)

    d = daemon.Daemon(env["bin_dir"], work, ["--tokens-file", tokens_file,
                                             "--web-listen", "127.0.0.1:0"])
    driver = None
    try:
        m = None
        deadline = time.time() + 10
        while m is None and time.time() < deadline:
            m = re.search(r'"web_port":(\d+)', d.log_text())
            time.sleep(0.05)
        if not check(m is not None, "motiondbd logs its web port"):
            return 1
        base = "http://127.0.0.1:%s/" % m.group(1)
        cli = Cli(env["bin_dir"], d.address, tokens["admin"])
        long_clip = os.path.join(work, "long_60_joints.bvh")
        write_long_clip(long_clip)
        cli.run("upload", "--recursive", corpus)
        long_id = json.loads(cli.run("upload", long_clip).splitlines()[0])["id"]
        listed = cli.clips()
        print("      library: %d clips" % len(listed))

        opts = webdriver.ChromeOptions()
        for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1440,960", "--user-data-dir=" + os.path.join(work, "chromium")):
            opts.add_argument(a)
        opts.binary_location = shutil.which("chromium")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        # The HTTPS daemon below has a self-signed certificate made by this test, which the
        # browser does not know.
        opts.set_capability("acceptInsecureCerts", True)
        driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
        downloads = os.path.join(work, "downloads")
        os.makedirs(downloads)
        driver.execute_cdp_cmd("Browser.setDownloadBehavior",
                               {"behavior": "allow", "downloadPath": downloads})
        driver.set_script_timeout(30)
        waiter = WebDriverWait(driver, 30)

        class Wait:
            """WebDriverWait that says what the page showed when it times out."""
            def until(self, cond):
                try:
                    return waiter.until(cond)
                except Exception:
                    errors = [e.text for e in driver.find_elements(By.CSS_SELECTOR, ".page-error, .err")]
                    logs = [l["message"] for l in driver.get_log("browser")]
                    print("      page at %s: errors %s; console %s" % (driver.current_url, errors, logs[-8:]))
                    raise
        wait = Wait()

        def go(hash_path):
            # Opens a page afresh: asking for the address already shown changes nothing (no
            # hashchange), so then the page is reloaded.
            url = base + "#" + hash_path
            if driver.current_url == url:
                driver.refresh()
            else:
                driver.get(url)

        def set_token(secret):
            driver.get(base + "#/upload")
            box = wait.until(lambda dr: dr.find_element(By.ID, "token-input"))
            box.send_keys(secret)
            driver.find_element(By.CSS_SELECTOR, "#token-form button").click()

        def rows():
            return driver.find_elements(By.CSS_SELECTOR, "#clip-rows tr")

        # --- Without a token the page is refused.
        go("/library")
        banner = wait.until(lambda dr: dr.find_element(By.ID, "banner") if dr.find_element(By.ID, "banner").is_displayed() else None)
        check("UNAUTHENTICATED" in driver.page_source or "Refused" in banner.text,
              "without a token the library is refused: " + banner.text[:80])
        check(not rows(), "without a token no clip is listed")

        # --- The library lists the corpus: the count and the names of every page = ListClips.
        set_token(tokens["admin"])
        go("/library")
        wait.until(lambda dr: len(rows()) > 0)
        count = driver.find_element(By.ID, "clip-count").get_attribute("data-count")
        check(count == str(len(listed)), "library count %s = ListClips %d" % (count, len(listed)))
        driver.find_element(By.CSS_SELECTOR, "#page-size option[value='250']").click()
        wait.until(lambda dr: len(rows()) == min(250, len(listed)))
        names = []
        while True:
            wait.until(lambda dr: all(r.get_attribute("data-id") for r in rows()))
            names += [(r.get_attribute("data-name"), r.get_attribute("data-id")) for r in rows()]
            nxt = driver.find_element(By.ID, "page-next")
            if not nxt.is_enabled():
                break
            first = rows()[0].get_attribute("data-id")
            nxt.click()
            wait.until(lambda dr: rows() and rows()[0].get_attribute("data-id") != first)
        check(names == [(c["name"], c["id"]) for c in listed],
              "library pages list the names and ids of ListClips in order (%d rows)" % len(names))
        driver.find_element(By.CSS_SELECTOR, "#page-size option[value='50']").click()
        time.sleep(2.5)  # previews animate
        driver.save_screenshot(os.path.join(shots, "library.png"))

        # --- Search narrows it.
        prefix = "dataset-1_bow"
        expect = cli.clips("--name-prefix", prefix)
        box = driver.find_element(By.ID, "search-prefix")
        box.clear()
        box.send_keys(prefix)
        driver.find_element(By.ID, "search-go").click()
        wait.until(lambda dr: len(rows()) == min(50, len(expect)) and
                   all(r.get_attribute("data-name").startswith(prefix) for r in rows()))
        check([r.get_attribute("data-id") for r in rows()] == [c["id"] for c in expect[:50]],
              "search '%s' narrows to ListClips' %d clips" % (prefix, len(expect)))

        # --- The 10,000-frame 60-joint clip opens and plays (timed in the page): opened from the
        # library as a click on its row does (the previews still loading), then loaded afresh.
        # Both are read on the browser's clock, so the test's polling adds nothing.
        go("/library")
        wait.until(lambda dr: rows())
        navigated = driver.execute_script(
            "const t = performance.now(); location.hash = '#/clip/' + arguments[0]; return t", long_id)
        wait.until(lambda dr: dr.execute_script("return window.__mdb.timing.playing"))
        timing = driver.execute_script("return window.__mdb.timing")
        print("      10,000-frame 60-joint clip page opened from the library: playing %.0f ms after "
              "the click (on the page's clock: GetClip %.0f ms, first %d frames of poses %.0f ms, "
              "scene drawn %.0f ms, controls ready %.0f ms, first frame after 0 drawn %.0f ms)" %
              (timing["start"] + timing["playing"] - navigated, timing["clip"], timing["firstFrames"],
               timing["poses"], timing["view"], timing["ready"], timing["playing"]))
        hud = driver.find_element(By.ID, "frame-counter")
        f0 = int(hud.get_attribute("data-frame"))
        canvas = driver.find_element(By.CSS_SELECTOR, "#view canvas")
        shot1 = canvas.screenshot_as_png
        time.sleep(0.6)
        f1 = int(hud.get_attribute("data-frame"))
        shot2 = canvas.screenshot_as_png
        check(f1 > f0, "the frame counter advances (%d -> %d)" % (f0, f1))
        check(shot1 != shot2, "two canvas screenshots 0.6 s apart differ")
        colours = driver.execute_script("""
            const c = document.querySelector('#view canvas');
            const t = document.createElement('canvas'); t.width = c.width; t.height = c.height;
            const g = t.getContext('2d'); g.drawImage(c, 0, 0);
            const d = g.getImageData(0, 0, t.width, t.height).data, seen = new Set();
            for (let i = 0; i < d.length; i += 4 * 7) seen.add(d[i] << 16 | d[i + 1] << 8 | d[i + 2]);
            return seen.size;""")
        check(colours > 20, "the canvas is not blank (%d colours)" % colours)
        for name, png in (("clip-long-1.png", shot1), ("clip-long-2.png", shot2)):
            with open(os.path.join(shots, name), "wb") as f:
                f.write(png)
        # Dropped frames: the clip frames the clock passed minus the clip frames drawn.
        driver.execute_script("window.__mdb.player.stats = {ticks: 0, framesShown: 0, skipped: 0, clock: 0, workMs: 0}")
        time.sleep(3)
        stats = driver.execute_script("return window.__mdb.player.stats")
        clock_frames = stats["clock"] * 60
        all_poses = driver.execute_script("return window.__mdb.timing.allPoses")
        print("      playback over %.2f s of clip time: %d animation frames, %d clip frames drawn of "
              "%.0f the clock passed (%.0f dropped, %.1f frames/s drawn, clip at 60); %.2f ms of page "
              "work per animation frame; every pose in at %s ms" %
              (stats["clock"], stats["ticks"], stats["framesShown"], clock_frames,
               max(0, clock_frames - stats["framesShown"]), stats["framesShown"] / max(1e-9, stats["clock"]),
               stats["workMs"] / max(1, stats["ticks"]), "%.0f" % all_poses if all_poses else "(not yet)"))
        check(all_poses is not None and
              driver.execute_script("const v = window.__mdb.views[0]; return v.available() === v.frames()"),
              "the rest of the poses arrived while it played")
        driver.refresh()  # the same page loaded afresh: HTML, modules, three.js, then the clip
        wait.until(lambda dr: dr.execute_script("return window.__mdb.timing.playing"))
        timing = driver.execute_script("return window.__mdb.timing")
        print("      10,000-frame 60-joint clip page loaded afresh: playing %.0f ms after navigation "
              "started (the page's own work from %.0f ms)" %
              (timing["start"] + timing["playing"], timing["start"]))

        # --- A major joint is lit in the chart and the 3D view.
        clip = next(c for c in listed if c["name"].startswith("dataset-1_walk"))
        go("/clip/" + clip["id"])
        bar = wait.until(lambda dr: dr.find_element(By.CSS_SELECTOR, "#energy .bar-row.major"))
        joint = int(bar.get_attribute("data-joint"))
        driver.execute_script("window.__mdb.player.pause(); window.__mdb.player.seek(1.0)")
        ActionChains(driver).move_to_element(bar).perform()
        wait.until(lambda dr: "lit" in bar.get_attribute("class"))
        lit_view = driver.execute_script("return window.__mdb.views[0].highlighted")
        lit_pixels = driver.execute_script("""
            const c = document.querySelector('#view canvas');
            const t = document.createElement('canvas'); t.width = c.width; t.height = c.height;
            const g = t.getContext('2d'); g.drawImage(c, 0, 0);
            const d = g.getImageData(0, 0, t.width, t.height).data; let n = 0;
            for (let i = 0; i < d.length; i += 4)
              if (d[i] > 200 && d[i + 1] > 190 && d[i + 2] < 140) n++;
            return n;""")
        row = driver.find_element(By.CSS_SELECTOR, "#limits tr[data-joint='%d']" % joint)
        check(lit_view == joint and lit_pixels > 20 and "lit" in row.get_attribute("class"),
              "hovering major joint %d's bar lights it in the 3D view (%d pixels) and the limits"
              % (joint, lit_pixels))
        driver.save_screenshot(os.path.join(shots, "clip.png"))

        # --- Download BVH saves DownloadClip's bytes.
        driver.find_element(By.ID, "download").click()
        saved = os.path.join(downloads, clip["name"] if clip["name"].endswith(".bvh") else clip["name"] + ".bvh")
        wait.until(lambda dr: os.path.exists(saved) and
                   not any(f.endswith(".crdownload") for f in os.listdir(downloads)))
        expected_bvh = os.path.join(work, "expected.bvh")
        cli.run("download", clip["id"], "-o", expected_bvh)
        with open(saved, "rb") as a, open(expected_bvh, "rb") as b:
            got, want = a.read(), b.read()
        check(got == want and "downloaded" in driver.find_element(By.ID, "clip-status").text,
              "Download BVH saves DownloadClip's %d bytes (%s)" % (len(want), os.path.basename(saved)))

        # --- The similar page shows FindSimilar's ids in its order.
        expect = cli.json("similar", clip["id"], "--limit", "5")["results"]
        go("/similar/" + clip["id"])
        wait.until(lambda dr: len(dr.find_elements(By.CSS_SELECTOR, "#similar-results .card")) == len(expect) + 1)
        shown = [c.get_attribute("data-id") for c in driver.find_elements(By.CSS_SELECTOR, "#similar-results .card:not(.query)")]
        check(shown == [r["id"] for r in expect], "the similar page shows FindSimilar's %d ids in order" % len(expect))
        time.sleep(1.5)
        driver.save_screenshot(os.path.join(shots, "similar.png"))

        # --- The plain cut shown is the engine's (the plain-cut BVH, posed by GetPoses), on a rig
        # whose moving root has a tilted parent: there moving B's world positions by the roots'
        # difference, as the page once did, is another clip.
        tilted = []
        for name, other in (("tilted_a.bvh", False), ("tilted_b.bvh", True)):
            path = os.path.join(work, name)
            write_tilted_clip(path, other)
            tilted.append(json.loads(cli.run("upload", path).splitlines()[0])["id"])
        go("/blend?a=%s&b=%s" % (tilted[0], tilted[1]))
        wait.until(lambda dr: dr.find_elements(By.ID, "cut-b"))
        cut_a = int(driver.find_element(By.ID, "cut-a").get_attribute("value"))
        cut_b = int(driver.find_element(By.ID, "cut-b").get_attribute("value"))
        driver.find_element(By.ID, "blend-preview").click()
        wait.until(lambda dr: dr.find_elements(By.CSS_SELECTOR, "#blend-curve svg path.series.blend"))
        probe = cut_a + 5
        shown = driver.execute_script("""
            const v = window.__mdb.views[0], P = v.meta.points, f = arguments[0];
            return {frames: v.frames(), pose: Array.from(v.poses.positions.subarray(f * P * 3, (f + 1) * P * 3))};""",
            probe)
        cut_bvh = os.path.join(work, "tilted_cut.bvh")
        cli.run("blend", tilted[0], tilted[1], "--cut-a", str(cut_a), "--cut-b", str(cut_b),
                "--plain-cut", "-o", cut_bvh)
        with open(cut_bvh, "rb") as f:
            cut_b64 = base64.b64encode(f.read()).decode()
        _, engine_pose = get_poses(base, tokens["read"],
                                   {"bvh": cut_b64, "first_frame": probe, "frame_count": 1})
        worst = max((abs(a - b) for a, b in zip(shown["pose"], engine_pose)), default=math.inf)
        check(shown["frames"] == cut_a + 60 - cut_b and len(shown["pose"]) == len(engine_pose)
              and worst < 1e-6,
              "the blend page's plain cut is the engine's: %d frames (cut_a %d + 60 - cut_b %d), "
              "frame %d within %.1g of GetPoses of the plain-cut BVH"
              % (shown["frames"], cut_a, cut_b, probe, worst))

        # --- A blend is previewed, stored and listed.
        walks = [c for c in listed if c["name"].startswith("dataset-1_walk")][:2]
        go("/blend?a=%s&b=%s" % (walks[0]["id"], walks[1]["id"]))
        wait.until(lambda dr: dr.find_elements(By.ID, "cut-b"))
        driver.find_element(By.ID, "blend-preview").click()
        wait.until(lambda dr: dr.find_elements(By.CSS_SELECTOR, "#blend-curve svg path.series.blend"))
        quality = driver.find_element(By.ID, "blend-quality").text
        check("plain cut" in quality, "the blend preview shows its quality figures")
        driver.find_element(By.ID, "blend-name").send_keys("web-blend-test")
        driver.find_element(By.ID, "blend-store").click()
        stored = wait.until(lambda dr: dr.find_element(By.ID, "blend-stored"))
        driver.execute_script("document.getElementById('blend-result').scrollIntoView()")
        time.sleep(1)
        driver.save_screenshot(os.path.join(shots, "blend.png"))
        stored_id = stored.get_attribute("href").split("/clip/")[1]
        go("/library?prefix=web-blend")
        wait.until(lambda dr: rows())
        check([r.get_attribute("data-id") for r in rows()] == [stored_id] and
              [c["id"] for c in cli.clips("--name-prefix", "web-blend")] == [stored_id],
              "the stored blend appears in the library and in ListClips")

        # --- A file uploads by the page; a bad file shows its LINE:COL error.
        good = os.path.join(env["fixtures"], "bvh", "rotation_orders.bvh")
        bad = os.path.join(env["fixtures"], "bad", "missing_hierarchy.bvh")
        go("/upload")
        driver.find_element(By.ID, "upload-files").send_keys(good + "\n" + bad)
        wait.until(lambda dr: len(dr.find_elements(By.CSS_SELECTOR, ".file-row[data-status]")) == 2)
        good_row = driver.find_element(By.CSS_SELECTOR, ".file-row[data-name='rotation_orders.bvh']")
        bad_row = driver.find_element(By.CSS_SELECTOR, ".file-row[data-name='missing_hierarchy.bvh']")
        check(good_row.get_attribute("data-status") == "ok" and
              any(c["name"] == "rotation_orders.bvh" for c in cli.clips("--name-prefix", "rotation_orders")),
              "a file uploaded by the page is stored")
        err = bad_row.find_element(By.CSS_SELECTOR, ".state").text
        check(re.search(r"\b1:1: expected 'HIERARCHY'", err) is not None, "the bad file shows its LINE:COL error: " + err)
        driver.save_screenshot(os.path.join(shots, "upload.png"))

        # --- Files dropped on the drop zone upload the same way (a DataTransfer of the files'
        # bytes, as a drag from the desktop delivers it), and a chosen folder uploads its .bvh files.
        dropped = [os.path.join(env["fixtures"], "bvh", "channel_subsets.bvh"),
                   os.path.join(env["fixtures"], "bad", "channels_7.bvh")]
        payload = []
        for path in dropped:
            with open(path, "rb") as f:
                payload.append([os.path.basename(path), f.read().decode("latin-1")])
        go("/upload")
        wait.until(lambda dr: dr.find_elements(By.ID, "drop"))
        driver.execute_script("""
            const dt = new DataTransfer();
            for (const [name, text] of arguments[0]) {
              const bytes = Uint8Array.from(text, (c) => c.charCodeAt(0));
              dt.items.add(new File([bytes], name));
            }
            const zone = document.getElementById('drop');
            for (const type of ['dragenter', 'dragover', 'drop'])
              zone.dispatchEvent(new DragEvent(type, {dataTransfer: dt, bubbles: true, cancelable: true}));""",
                              payload)
        wait.until(lambda dr: len(dr.find_elements(By.CSS_SELECTOR, ".file-row[data-status]")) == 2)
        ok_row = driver.find_element(By.CSS_SELECTOR, ".file-row[data-name='channel_subsets.bvh']")
        bad_row = driver.find_element(By.CSS_SELECTOR, ".file-row[data-name='channels_7.bvh']")
        check(ok_row.get_attribute("data-status") == "ok" and
              [c["name"] for c in cli.clips("--name-prefix", "channel_subsets")] == ["channel_subsets.bvh"],
              "a file dropped on the page is stored")
        err = bad_row.find_element(By.CSS_SELECTOR, ".state").text
        check(re.search(r"\b9:12: expected a channel count", err) is not None,
              "a dropped bad file shows its LINE:COL error: " + err)
        folder = os.path.join(work, "folder")
        os.makedirs(os.path.join(folder, "inner"))
        shutil.copy(os.path.join(env["fixtures"], "bvh", "names_with_spaces.bvh"), os.path.join(folder, "inner"))
        with open(os.path.join(folder, "notes.txt"), "w") as f:
            f.write("not a clip\n")
        go("/upload")
        driver.find_element(By.ID, "upload-folder").send_keys(folder)
        wait.until(lambda dr: dr.find_elements(By.CSS_SELECTOR, ".file-row[data-status]"))
        rows_shown = driver.find_elements(By.CSS_SELECTOR, ".file-row")
        check(len(rows_shown) == 1 and rows_shown[0].get_attribute("data-status") == "ok" and
              "inner/names_with_spaces.bvh" in rows_shown[0].text and
              cli.clips("--name-prefix", "names_with_spaces"),
              "a chosen folder uploads its .bvh files (and only those)")

        # --- A read token can look but cannot delete or upload; it sees the clip count too.
        set_token(tokens["read"])
        go("/library")
        wait.until(lambda dr: rows() and dr.find_element(By.ID, "clip-count").get_attribute("data-count"))
        count = driver.find_element(By.ID, "clip-count").get_attribute("data-count")
        now_listed = len(cli.clips())
        check(count == str(now_listed), "a read token sees the clip count %s = ListClips %d" % (count, now_listed))
        box = driver.find_element(By.ID, "search-prefix")
        box.send_keys("dataset-1_bow")
        driver.find_element(By.ID, "search-go").click()
        bows = len(cli.clips("--name-prefix", "dataset-1_bow"))
        wait.until(lambda dr: dr.find_element(By.ID, "clip-count").get_attribute("data-count") == str(bows))
        check("matching" in driver.find_element(By.ID, "clip-count").text,
              "the count follows the search (%d matching clips)" % bows)
        go("/clip/" + clip["id"])
        wait.until(lambda dr: dr.find_elements(By.ID, "delete"))
        driver.find_element(By.ID, "delete").click()
        driver.switch_to.alert.accept()
        wait.until(lambda dr: "PERMISSION_DENIED" in dr.find_element(By.ID, "clip-status").text)
        check(any(c["id"] == clip["id"] for c in cli.clips("--name-prefix", clip["name"])),
              "a read token cannot delete (PERMISSION_DENIED shown, the clip is kept)")
        go("/upload")
        other = os.path.join(env["fixtures"], "bvh", "one_frame.bvh")
        driver.find_element(By.ID, "upload-files").send_keys(other)
        wait.until(lambda dr: dr.find_elements(By.CSS_SELECTOR, ".file-row[data-status]"))
        row = driver.find_element(By.CSS_SELECTOR, ".file-row[data-status]")
        check(row.get_attribute("data-status") == "error" and "PERMISSION_DENIED" in row.text and
              not cli.clips("--name-prefix", "one_frame"),
              "a read token cannot upload: " + row.find_element(By.CSS_SELECTOR, ".state").text)

        # --- Over HTTPS: a daemon with TLS (a certificate made here with openssl) and tokens
        # serves the pages and the API on https://; the page refuses without a token, lists with
        # one and uploads through it.
        cert, key = os.path.join(work, "web.pem"), os.path.join(work, "web.key")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                        "ec_paramgen_curve:prime256v1", "-nodes", "-days", "2", "-subj", "/CN=127.0.0.1",
                        "-addext", "subjectAltName=IP:127.0.0.1", "-keyout", key, "-out", cert],
                       check=True, capture_output=True)
        tls_work = os.path.join(work, "tls")
        os.makedirs(tls_work)
        tls_daemon = daemon.Daemon(env["bin_dir"], tls_work, [
            "--tokens-file", tokens_file, "--web-listen", "127.0.0.1:0", "--tls-cert", cert, "--tls-key", key])
        try:
            m = None
            deadline = time.time() + 10
            while m is None and time.time() < deadline:
                m = re.search(r'"web_port":(\d+)', tls_daemon.log_text())
                time.sleep(0.05)
            if check(m is not None, "the TLS daemon logs its web port"):
                base = "https://127.0.0.1:%s/" % m.group(1)
                go("/library")
                wait.until(lambda dr: dr.find_element(By.ID, "banner").is_displayed())
                check(driver.execute_script("return location.protocol") == "https:" and not rows(),
                      "over HTTPS without a token the library is refused")
                set_token(tokens["admin"])
                driver.find_element(By.ID, "upload-files").send_keys(good)
                wait.until(lambda dr: dr.find_elements(By.CSS_SELECTOR, ".file-row[data-status]"))
                uploaded = driver.find_element(By.CSS_SELECTOR, ".file-row[data-status]").get_attribute("data-status")
                go("/library")
                wait.until(lambda dr: rows())
                check(uploaded == "ok" and [r.get_attribute("data-name") for r in rows()] == ["rotation_orders.bvh"] and
                      driver.find_element(By.ID, "clip-count").get_attribute("data-count") == "1",
                      "over HTTPS with a token the page uploads and lists (%s)" % base)
        finally:
            check(tls_daemon.stop() == 0, "the TLS daemon exits 0 on SIGTERM")
        print("      screenshots in " + shots)
    finally:
        if driver is not None:
            driver.quit()
        rc = d.stop()
        check(rc == 0, "motiondbd exits 0 on SIGTERM")
    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        return 1
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
