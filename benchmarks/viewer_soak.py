#!/usr/bin/python3
"""cvg-view under load: CLIENTS clients for SECONDS seconds, each asking in a loop for frames of
random cameras around a scene (the page's coarse and full sizes, as JPEG and PNG), its scene,
its stats, and now and then a hostile request; a client in four stops reading its reply half-way
(a stalled tab). Reports requests, errors (any status other than the expected, any failed
connection), frames per second, and the server's resident memory sampled every second (from
/proc), so that growth shows. Asserts nothing: a benchmark (docs/viewer.md quotes it).

  benchmarks/viewer_soak.py --view build/tools/cvg-view/cvg-view --scene scenes/first-scene.yaml
"""
import argparse
import json
import math
import random
import re
import socket
import subprocess
import threading
import time
import urllib.error
import urllib.request


def rss_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def camera(rng, at, distance):
    az, el = rng.uniform(0, 2 * math.pi), rng.uniform(-1.2, 1.2)
    eye = [at[0] + distance * math.cos(el) * math.sin(az), at[1] + distance * math.sin(el),
           at[2] + distance * math.cos(el) * math.cos(az)]
    return "eye=%s&at=%s&up=0,1,0&fov=30" % (",".join(map(repr, eye)), ",".join(map(repr, at)))


def stalled_request(port, path):
    """Sends a request and reads only the first bytes of the reply, then holds the socket."""
    s = socket.create_connection(("127.0.0.1", port))
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode())
    s.recv(16)
    time.sleep(2)
    s.close()


def client(index, port, at, distance, deadline, stats, lock):
    rng = random.Random(index)
    base = f"http://127.0.0.1:{port}"
    while time.time() < deadline:
        kind = rng.random()
        size, fmt = rng.choice([(64, "jpeg"), (128, "jpeg"), (256, "png")])
        path, expected = (f"/api/frame?width={size}&height={size}&format={fmt}&client=c{index}&"
                          + camera(rng, at, distance), (200, 409))
        if kind < 0.1:
            path, expected = "/api/scene", (200,)
        elif kind < 0.15:
            path, expected = "/api/stats", (200,)
        elif kind < 0.2:
            path, expected = rng.choice(["/../../etc/passwd", "/api/frame?width=-1",
                                         "/api/frame?mode=nope"]), (400, 404)
        try:
            if index % 4 == 3 and kind > 0.9:
                stalled_request(port, path)
                status, frame = 200, False
            else:
                with urllib.request.urlopen(base + path, timeout=60) as r:
                    r.read()
                    status, frame = r.status, path.startswith("/api/frame")
        except urllib.error.HTTPError as e:
            status, frame = e.code, False
        except OSError as e:
            status, frame = str(e), False
        with lock:
            stats["requests"] += 1
            stats["frames"] += frame and status == 200
            if status not in expected:
                stats["errors"] += 1
                stats["error_kinds"][str(status)] = stats["error_kinds"].get(str(status), 0) + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--view", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--encode-frames", type=int, default=0,
                    help="first, this many 512² PNG frames one at a time: the server's encoding "
                         "time per frame (X-Encode-Seconds), median and max")
    args = ap.parse_args()
    server = subprocess.Popen([args.view, args.scene, "--port", "0"], stdout=subprocess.PIPE,
                              text=True)
    port = int(re.search(r":(\d+)/", server.stdout.readline()).group(1))
    base = f"http://127.0.0.1:{port}"
    with urllib.request.urlopen(base + "/api/frame?width=32&height=32") as r:
        cam = json.loads(r.headers["X-Camera"])
    at = cam["at"]
    distance = math.dist(cam["eye"], at)
    encode = []
    rng = random.Random(0)
    for _ in range(args.encode_frames):
        with urllib.request.urlopen(base + "/api/frame?width=512&height=512&"
                                    + camera(rng, at, distance)) as r:
            r.read()
            encode.append(1000 * float(r.headers["X-Encode-Seconds"]))
    encode.sort()
    stats = {"requests": 0, "frames": 0, "errors": 0, "error_kinds": {}}
    lock = threading.Lock()
    deadline = time.time() + args.seconds
    threads = [threading.Thread(target=client, args=(i, port, at, distance, deadline, stats, lock))
               for i in range(args.clients)]
    memory = [rss_mib(server.pid)]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        time.sleep(1)
        memory.append(rss_mib(server.pid))
    for t in threads:
        t.join()
    with urllib.request.urlopen(base + "/") as r:
        alive = r.status
    server.send_signal(2)
    code = server.wait(timeout=30)
    third = max(1, len(memory) // 3)
    print(json.dumps({
        "encode_ms_median": encode[len(encode) // 2] if encode else None,
        "encode_ms_max": encode[-1] if encode else None,
        "clients": args.clients, "seconds": args.seconds, **stats,
        "frames_per_second": stats["frames"] / args.seconds,
        "rss_mib_start": memory[0], "rss_mib_max": max(memory),
        "rss_mib_mean_first_third": sum(memory[:third]) / third,
        "rss_mib_mean_last_third": sum(memory[-third:]) / third,
        "alive_after": alive, "exit_status": code}, indent=2))


if __name__ == "__main__":
    main()
