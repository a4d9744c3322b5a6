"""Access checks for LookOut's web servers, as aiohttp middleware: Host, Origin and a start-up token.

Any web page can make the browser send requests to a server on 127.0.0.1 (a cross-origin POST with a
`text/plain` body needs no preflight), and a DNS-rebinding name (attacker.example resolving to
127.0.0.1) can make it read the answers. So every request is checked, before any handler runs:

* Host must name this server: a loopback name (localhost, 127.0.0.1, ::1), the address it is bound to
  or an extra name given at start; bound to all interfaces (0.0.0.0, ::), any name, and the token
  guards it;
* Origin, when the browser sends one, must be this server's own origin (scheme, Host and port);
* the token, when required (bound to an address that is not loopback), must come with the request:
  `?token=` in the URL (the printed link; the answer sets a cookie for later requests), that cookie,
  or the `X-LookOut-Token` header. It is made at start and printed with the URL.

Use: `policy = AccessPolicy.for_address(host)`, `protect(app, policy)` before the app starts, and
print `policy.url(url)` and `policy.warning()`.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from collections.abc import Iterable
from dataclasses import dataclass

from aiohttp import hdrs, web
from aiohttp.typedefs import Handler, Middleware
from yarl import URL

TOKEN_HEADER = "X-LookOut-Token"
TOKEN_QUERY = "token"
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
WILDCARD_ADDRESSES = frozenset({"", "0.0.0.0", "::"})


def is_loopback(host: str) -> bool:
    """True for a loopback name or address: localhost, *.localhost, 127.0.0.0/8, ::1."""
    name = host.strip("[]").lower()
    if name == "localhost" or name.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True, slots=True)
class AccessPolicy:
    """Which Host names a server answers (None: any), its token and whether requests must carry it."""

    host_names: frozenset[str] | None
    token: str
    token_required: bool
    bound: str = "127.0.0.1"

    @classmethod
    def for_address(cls, host: str, token: str | None = None, names: Iterable[str] = ()) -> AccessPolicy:
        """The policy of a server bound to `host`: the token is required unless `host` is loopback."""
        token = token or secrets.token_urlsafe(18)
        bound = host.strip("[]").lower()
        if bound in WILDCARD_ADDRESSES:
            return cls(None, token, True, host)
        allowed = LOOPBACK_NAMES | {bound} | {name.strip("[]").lower() for name in names}
        return cls(frozenset(allowed), token, not is_loopback(bound), host)

    def url(self, url: str) -> str:
        """`url` as printed at start: with the token in it when the token is required."""
        return str(URL(url).update_query({TOKEN_QUERY: self.token})) if self.token_required else url

    def warning(self) -> str | None:
        """What to tell the operator at start when the server is reachable from other machines."""
        if not self.token_required:
            return None
        where = "all network interfaces" if self.host_names is None else f"{self.bound}"
        return (
            f"serving on {where}: anyone who can reach this machine and has the link (it carries the "
            "token) can use it; the token is required on every request"
        )

    def allows_host(self, name: str) -> bool:
        """True when a request whose Host header names `name` is for this server."""
        return self.host_names is None or name.strip("[]").lower() in self.host_names

    def cookie_name(self, port: int | None) -> str:
        """The token cookie's name: per port, as cookies are shared by every port of a host."""
        return f"lookout-token-{port or 0}"


POLICY_KEY = web.AppKey("access_policy", AccessPolicy)


def _refuse(reason: str) -> web.HTTPForbidden:
    return web.HTTPForbidden(text=f"refused: {reason}\n")


def _request_origin(request: web.Request, host: str) -> URL | None:
    try:
        return URL.build(scheme=request.scheme, authority=host).origin()
    except ValueError:
        return None


def _token_from(request: web.Request, policy: AccessPolicy, port: int | None) -> tuple[str | None, bool]:
    """The token the request carries and whether it came in the URL (then a cookie is set)."""
    if TOKEN_HEADER in request.headers:
        return request.headers[TOKEN_HEADER], False
    if TOKEN_QUERY in request.query:
        return request.query[TOKEN_QUERY], True
    return request.cookies.get(policy.cookie_name(port)), False


def check_request(request: web.Request, policy: AccessPolicy) -> tuple[int | None, bool]:
    """Raise HTTPForbidden (bad Host or Origin) or HTTPUnauthorized (no or wrong token) unless the request
    passes; (port, set the token cookie) otherwise."""
    host = request.headers.get(hdrs.HOST, "")
    own = _request_origin(request, host) if host else None
    if own is None or own.host is None:
        raise _refuse(f"no valid Host header ({host!r})")
    if not policy.allows_host(own.host):
        raise _refuse(f"Host {own.host!r} is not this server (DNS rebinding?)")
    origin = request.headers.get(hdrs.ORIGIN)
    if origin is not None:
        try:
            theirs = URL(origin).origin()
        except ValueError:
            theirs = None
        if theirs != own:
            raise _refuse(f"cross-origin request from {origin!r}")
    set_cookie = False
    if policy.token_required:
        given, set_cookie = _token_from(request, policy, own.port)
        if given is None or not hmac.compare_digest(given.encode(), policy.token.encode()):
            # 401, not 403: the request may be fine, it lacks the credential
            text = "refused: the token is missing or wrong; open the link printed at start\n"
            raise web.HTTPUnauthorized(text=text)
    return own.port, set_cookie


def access_middleware(policy: AccessPolicy) -> Middleware:
    """Middleware that applies `policy` to every request (see the module docstring)."""

    @web.middleware
    async def guard(request: web.Request, handler: Handler) -> web.StreamResponse:
        port, set_cookie = check_request(request, policy)
        response = await handler(request)
        if set_cookie and not response.prepared:
            response.set_cookie(
                policy.cookie_name(port), policy.token, httponly=True, samesite="Strict", path="/"
            )
        return response

    return guard


def protect(app: web.Application, policy: AccessPolicy) -> None:
    """Check every request to `app` against `policy` (first of its middlewares); call before it starts."""
    app[POLICY_KEY] = policy
    app.middlewares.insert(0, access_middleware(policy))
