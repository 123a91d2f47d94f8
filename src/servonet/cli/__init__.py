"""Command-line apps (Hydra), one module with a ``main()`` each.

``servonet-render``, ``-collect``, ``-data``, ``-train``, ``-export``, ``-servo``,
``-evaluate``, ``-twin``, ``-workspace``.

Every app composes from :data:`servonet.conf.CONFIG_PATH`.
"""
