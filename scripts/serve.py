#!/usr/bin/env python3
"""Serves the built app (dist/) on http://127.0.0.1:8080 with the cross-origin isolation headers
that threads need (Cross-Origin-Opener-Policy: same-origin, Cross-Origin-Embedder-Policy:
require-corp). `--no-isolation` leaves them out: the app then runs on one thread and says why."""

import argparse
import functools
import http.server
import os
import sys


class Handler(http.server.SimpleHTTPRequestHandler):
    isolation = True
    extensions_map = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".js": "text/javascript",
        ".mjs": "text/javascript",
        ".json": "application/json",
        ".webmanifest": "application/manifest+json",
    }

    def end_headers(self):
        if self.isolation:
            self.send_header("Cross-Origin-Opener-Policy", "same-origin")
            self.send_header("Cross-Origin-Embedder-Policy", "require-corp")
        self.send_header("Cache-Control", "no-cache")
        super().end_headers()

    def log_message(self, fmt, *args):
        if os.environ.get("TANKSEG_SERVER_LOG"):
            super().log_message(fmt, *args)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--port", type=int, default=8080)
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), "..", "dist"))
    ap.add_argument("--no-isolation", action="store_true", help="serve without COOP/COEP (one thread)")
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    if not os.path.isfile(os.path.join(root, "index.html")):
        sys.exit(f"{root} has no index.html: build the app first (npm run build)")
    Handler.isolation = not a.no_isolation
    server = http.server.ThreadingHTTPServer((a.host, a.port), functools.partial(Handler, directory=root))
    mode = "cross-origin isolated" if Handler.isolation else "WITHOUT isolation headers (one thread)"
    print(f"tankseg is served at http://{a.host}:{a.port}/  ({mode}; Ctrl-C stops)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
