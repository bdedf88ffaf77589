"""A real OpenSSH server (Debian's openssh-server, /usr/sbin/sshd) on a free
loopback port, for the flash and the campaign-over-ssh tests: a throw-away
host key and user key, authorized_keys and a known_hosts file in a temporary
directory, no PAM, no password. It lets in the user the test runs as (root
with its key only: PermitRootLogin prohibit-password)."""
import os
import pwd
import socket
import subprocess
import time


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LoopbackSshd:
    def __init__(self, tmp, path_first=None):
        """tmp: a private temporary directory. path_first: a directory put first
        on the PATH of the sessions (sshd gives its sessions its own PATH, not
        ours, so it is set with SetEnv)."""
        self.tmp = tmp
        self.user = pwd.getpwuid(os.geteuid()).pw_name
        self.host_key = os.path.join(tmp, "host_ed25519")
        self.user_key = os.path.join(tmp, "user_ed25519")
        self.known_hosts = os.path.join(tmp, "known_hosts")
        self.config = os.path.join(tmp, "sshd_config")
        self.log = os.path.join(tmp, "sshd.log")
        for key in (self.host_key, self.user_key):
            subprocess.run(["ssh-keygen", "-q", "-t", "ed25519", "-N", "", "-C", "rigidlift-test",
                            "-f", key], check=True)
        with open(self.user_key + ".pub") as f:
            public = f.read()
        with open(os.path.join(tmp, "authorized_keys"), "w") as f:
            f.write(public)
        self.path = ":".join(([path_first] if path_first else []) +
                             ["/usr/local/bin", "/usr/sbin", "/usr/bin", "/sbin", "/bin"])
        if os.geteuid() == 0:
            # sshd's privilege separation directory (Debian's unit creates it).
            os.makedirs("/run/sshd", mode=0o755, exist_ok=True)
        self.proc = None
        for _ in range(5):  # another process may take the free port first
            self.port = free_port()
            if self._start():
                break
        else:
            raise RuntimeError(f"sshd did not start: {self._log()}")
        with open(self.host_key + ".pub") as f:
            key = " ".join(f.read().split()[:2])
        with open(self.known_hosts, "w") as f:
            f.write(f"[127.0.0.1]:{self.port} {key}\n")
        self.dest = f"{self.user}@127.0.0.1"

    def _start(self):
        with open(self.config, "w") as f:
            f.write(f"""ListenAddress 127.0.0.1
Port {self.port}
HostKey {self.host_key}
PidFile {os.path.join(self.tmp, "sshd.pid")}
AuthorizedKeysFile {os.path.join(self.tmp, "authorized_keys")}
AuthenticationMethods publickey
PubkeyAuthentication yes
PasswordAuthentication no
KbdInteractiveAuthentication no
PermitRootLogin prohibit-password
# No PAM: the keys are all it checks, and no PAM session modules (loginuid)
# that fail in a container.
UsePAM no
# The key files are in a temporary directory under /tmp (world-writable),
# which StrictModes would refuse.
StrictModes no
AllowUsers {self.user}
# The sessions' HOME is the temporary directory: the login scripts of the
# user running the tests (here root's .bashrc, whose pyenv set-up takes 2 s
# a session) stay out of the tests. The sessions still start in the real home.
SetEnv PATH={self.path} HOME={self.tmp}
LogLevel VERBOSE
""")
        with open(self.log, "w") as log:
            self.proc = subprocess.Popen(["/usr/sbin/sshd", "-D", "-f", self.config, "-e"],
                                         stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                return False
            if "Server listening" in self._log():
                return True
            time.sleep(0.05)
        self.stop()
        return False

    def _log(self):
        with open(self.log) as f:
            return f.read()

    def options(self):
        """ssh -o options that reach this server with the throw-away keys only."""
        return [f"IdentityFile={self.user_key}", "IdentitiesOnly=yes",
                f"UserKnownHostsFile={self.known_hosts}", "GlobalKnownHostsFile=/dev/null",
                "StrictHostKeyChecking=yes", "BatchMode=yes"]

    def ssh_command(self):
        """An ssh command line (without the destination) that reaches it."""
        cmd = ["ssh", "-p", str(self.port)]
        for o in self.options():
            cmd += ["-o", o]
        return cmd

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=10)
