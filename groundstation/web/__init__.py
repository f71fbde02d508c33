"""The operator's browser page served by ``mavp ground`` (:mod:`groundstation.web.server`)."""

from groundstation.web.server import GroundWeb, WebServerError

__all__ = ["GroundWeb", "WebServerError"]
