"""Command-line apps (Hydra): ``servonet-render``, ``-collect``, ``-data``, ``-train``,
``-export``, ``-servo``, ``-evaluate``, ``-twin``, ``-workspace``; each module has a ``main()``.

Every app composes from :data:`servonet.conf.CONFIG_PATH`.
"""
