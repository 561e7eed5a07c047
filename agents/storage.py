"""Where an Optuna study lives: a journal file, or a database that workers may join at once.

``postgresql://`` URLs are read as ``postgresql+psycopg://`` (psycopg 3, in the ``tune`` extra),
which works with SQLAlchemy 2.0 and 2.1 alike. Storage and study are created under a PostgreSQL
advisory lock (:func:`creation_lock`), so any number of workers may start at the same moment on
a fresh database.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["CREATION_LOCK", "check_storage", "creation_lock", "database_url", "make_storage"]


def check_storage(storage: str) -> str:
    """Return ``storage`` if it is a journal file path or a database URL whose driver imports.

    Parameters
    ----------
    storage : str
        A path ending in ``.log`` or an Optuna database URL.

    Returns
    -------
    str
        ``storage``, unchanged.

    Raises
    ------
    ValueError
        If ``storage`` is neither, names an unknown database, or its driver is not installed.
    """
    if storage.endswith(".log"):
        return storage
    if "://" not in storage:
        raise ValueError(
            "storage must be a database URL (sqlite:///f.db, postgresql://..., mysql://...) "
            f"or a journal file path ending in .log, got {storage!r}"
        )
    import sqlalchemy

    try:
        url = sqlalchemy.engine.make_url(database_url(storage))
        url.get_dialect().import_dbapi()
    except sqlalchemy.exc.ArgumentError as exc:  # the password is not in the message
        raise ValueError(f"storage must be a database URL: {exc}") from None
    except ImportError as exc:
        raise ValueError(
            f"storage {url.drivername}:// needs a database driver that is not installed "
            f"({exc}); pip install 'sphereroll[tune]' installs the one of postgresql://"
        ) from None
    return storage


def database_url(storage: str) -> str:
    """The SQLAlchemy URL of a database ``storage``: ``postgresql://`` with psycopg 3.

    Parameters
    ----------
    storage : str
        An Optuna database URL.

    Returns
    -------
    str
        ``storage`` with ``postgresql://`` read as ``postgresql+psycopg://``, the driver the
        ``tune`` extra installs; any other URL, with or without a driver, unchanged.
    """
    scheme, sep, rest = storage.partition("://")
    return f"postgresql+psycopg://{rest}" if sep and scheme == "postgresql" else storage


#: The PostgreSQL advisory lock held while a worker creates the tables or joins the study
#: (one 64-bit key per database: the bytes of ``b"sphrtune"``).
CREATION_LOCK = int.from_bytes(b"sphrtune", "big")


@contextmanager
def creation_lock(storage: str) -> Iterator[None]:
    """Hold the PostgreSQL advisory lock ``CREATION_LOCK`` of ``storage``'s database.

    Workers started together against a fresh database would otherwise all create Optuna's
    tables at once, and all but one fail (``IntegrityError`` on ``pg_type_typname_nsp_index``).
    The lock is the session's, on a connection of its own that the block closes: the server
    releases it then, or when the worker dies and its connection drops.

    Parameters
    ----------
    storage : str
        A journal file path or an Optuna database URL; only PostgreSQL is locked, every other
        storage gets a block without a lock.

    Yields
    ------
    None
        While the lock is held.
    """
    if storage.endswith(".log"):
        yield
        return
    import sqlalchemy

    url = sqlalchemy.engine.make_url(database_url(storage))
    if url.get_backend_name() != "postgresql":
        yield
        return
    # Without a pool, closing the connection ends the session, which releases the lock.
    engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
    try:
        with engine.connect() as connection:
            connection.execute(sqlalchemy.text(f"SELECT pg_advisory_lock({CREATION_LOCK})"))
            yield
    finally:
        engine.dispose()


def make_storage(storage: str):
    """An Optuna storage: a journal file for a path ending in ``.log``, else a database.

    Parameters
    ----------
    storage : str
        A path ending in ``.log`` (its folder is created) or an Optuna database URL
        (``postgresql://`` is read as ``postgresql+psycopg://``, see `database_url`).

    Returns
    -------
    optuna.storages.BaseStorage
        A ``JournalStorage`` or an ``RDBStorage``, whose tables exist: on PostgreSQL they are
        created under `creation_lock`, so any number of workers may call this at once.
    """
    import optuna
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    if check_storage(storage).endswith(".log"):
        path = Path(storage)
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    with creation_lock(storage):
        return optuna.storages.RDBStorage(database_url(storage))
