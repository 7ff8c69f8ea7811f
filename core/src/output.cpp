// Writing outputs without losing anything (docs/RELIABILITY.md, "Never lose work"): what may be
// written where, the temporary files of an OutputSet, the folders an OutputFolder makes, and what an
// interrupted run removes.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "furnigraph/error.h"
#include "furnigraph/io.h"

namespace fs = std::filesystem;

namespace fg {
namespace {

/// What this process must remove when it is interrupted, and the inputs it must not write over.
/// Never destroyed: the thread that handles a signal may use it while the process exits.
struct Registry {
  std::mutex mutex;
  std::vector<std::string> temporaries;
  std::vector<std::string> folders;  ///< made by OutputFolder, in the order made
  std::vector<std::pair<dev_t, ino_t>> inputs;
  bool placed = false;  ///< a commit has put outputs in place
};

Registry& registry() {
  static Registry* r = new Registry;
  return *r;
}

void forget(std::vector<std::string>& list, const std::string& item) {
  const auto it = std::find(list.begin(), list.end(), item);
  if (it != list.end()) list.erase(it);
}

/// Whether `file` lies inside folder `dir` (both as given: relative to the same working folder).
bool inside(const fs::path& file, const fs::path& dir) {
  const fs::path f = file.lexically_normal(), d = dir.lexically_normal();
  auto fi = f.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++fi)
    if (di->empty())
      continue;  // "scenes/" ends in an empty element
    else if (fi == f.end() || *fi != *di)
      return false;
  return fi != f.end();
}

std::string errnoText() {
  return std::strerror(errno);
}

/// `name` cut to at most `n` bytes, not inside a UTF-8 sequence.
std::string cutName(const std::string& name, std::size_t n) {
  if (name.size() <= n) return name;
  std::size_t k = n;
  while (k > 0 && (static_cast<unsigned char>(name[k]) & 0xC0) == 0x80) --k;
  return name.substr(0, k);
}

/// A new, empty temporary file beside `target`, created exclusively and registered for removal on a
/// signal under the same lock, so that no signal can miss it. Its name ".NAME.tmpXXXXXX" keeps within
/// NAME_MAX however long NAME is.
std::string createTemporary(const fs::path& dir, const std::string& target_name, const std::string& path) {
  static constexpr char kChars[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  static constexpr std::size_t kSuffix = 6;
  const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  const std::size_t limit = name_max > 0 ? std::size_t(name_max) : 255;
  const std::string stem = "." + cutName(target_name, limit - 5 - kSuffix) + ".tmp";
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string suffix(kSuffix, 'a');
    for (char& c : suffix) c = kChars[rd() % (sizeof(kChars) - 1)];
    const std::string tmp = (dir / (stem + suffix)).string();
    Registry& reg = registry();
    std::lock_guard<std::mutex> lock(reg.mutex);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      reg.temporaries.push_back(tmp);
      return tmp;
    }
    if (errno != EEXIST) throw OutputError(path, "cannot write: " + errnoText());
  }
  throw OutputError(path, "cannot write: no free temporary file name in '" + dir.string() + "'");
}

void removeTemporary(const std::string& tmp) {
  Registry& reg = registry();
  std::lock_guard<std::mutex> lock(reg.mutex);
  ::unlink(tmp.c_str());
  forget(reg.temporaries, tmp);
}

/// Renames `tmp` to `target` only when `target` does not exist (atomically: a file another process
/// made meanwhile is never replaced). False with errno EEXIST when it exists.
bool renameNoReplace(const std::string& tmp, const std::string& target) {
  if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target.c_str(), RENAME_NOREPLACE) == 0) return true;
  if (errno != EINVAL && errno != ENOSYS) return false;
  // A file system without RENAME_NOREPLACE: link() fails with EEXIST just the same.
  if (::link(tmp.c_str(), target.c_str()) != 0) return false;
  ::unlink(tmp.c_str());
  return true;
}

}  // namespace

void protectInput(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;
  Registry& reg = registry();
  std::lock_guard<std::mutex> lock(reg.mutex);
  reg.inputs.emplace_back(st.st_dev, st.st_ino);
}

OutputTarget checkOutputPath(const std::string& path, bool overwrite) {
  if (path.empty()) throw InputError("", "an output file name is empty");
  OutputTarget t;
  t.path = path;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno != ENOENT) throw OutputError(path, "cannot write: " + errnoText());
    return t;
  }
  if (S_ISLNK(st.st_mode)) {
    if (!overwrite)
      throw InputError(path, "already exists (a symbolic link; use --force to replace the file it points to)");
    std::error_code ec;
    const fs::path resolved = fs::canonical(path, ec);
    if (ec || ::stat(resolved.c_str(), &st) != 0)
      throw InputError(path, "is a symbolic link to nothing; remove it or give another name");
    t.path = resolved.string();
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory; give a file name to write");
  if (!S_ISREG(st.st_mode))
    throw InputError(path,
                     "is not a regular file (a device, a FIFO or a socket); FurniGraph writes regular files only");
  {
    Registry& reg = registry();
    std::lock_guard<std::mutex> lock(reg.mutex);
    for (const auto& [dev, ino] : reg.inputs)
      if (dev == st.st_dev && ino == st.st_ino)
        throw InputError(path, "is an input of this command; write the output to another file");
  }
  if (!overwrite) throw InputError(path, "already exists (use --force to replace it)");
  t.exists = true;
  t.mode = unsigned(st.st_mode & 07777);
  return t;
}

OutputSet::~OutputSet() {
  for (const Entry& e : entries_) removeTemporary(e.tmp);
}

void OutputSet::add(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write) {
  const OutputTarget target = checkOutputPath(path, overwrite);
  for (const Entry& e : entries_)
    if (fs::path(e.target).lexically_normal() == fs::path(target.path).lexically_normal())
      throw InputError(path, "is written twice by the same command");
  const fs::path tp(target.path);
  const fs::path dir = tp.has_parent_path() ? tp.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw OutputError(path, "cannot write: folder '" + dir.string() + "' does not exist");
  const std::string tmp = createTemporary(dir, tp.filename().string(), path);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw OutputError(path, "cannot write: " + errnoText());
      write(out);
      out.flush();
      if (!out) throw OutputError(path, "writing failed (disk full?)");
    }
    // The replaced file's permissions carry over (a private 0600 file stays private).
    if (target.exists && ::chmod(tmp.c_str(), mode_t(target.mode)) != 0)
      throw OutputError(path, "cannot keep the file's permissions: " + errnoText());
    // fsync so that a crash after the rename cannot leave an empty file behind.
    const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const std::string why = errnoText();
      if (fd >= 0) ::close(fd);
      throw OutputError(path, "writing failed: " + why);
    }
    ::close(fd);
  } catch (...) {
    removeTemporary(tmp);
    throw;
  }
  entries_.push_back({path, target.path, tmp, overwrite});
}

void OutputSet::commit() {
  Registry& reg = registry();
  // Held throughout: an interrupting signal waits until every file is in place or none is.
  std::lock_guard<std::mutex> lock(reg.mutex);
  std::vector<std::string> placed;  // new files put in place; removed again if a later one fails
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    const Entry& e = entries_[k];
    const bool ok = e.overwrite ? ::rename(e.tmp.c_str(), e.target.c_str()) == 0 : renameNoReplace(e.tmp, e.target);
    if (ok) {
      forget(reg.temporaries, e.tmp);
      if (!e.overwrite) placed.push_back(e.target);
      continue;
    }
    const int err = errno;
    for (const std::string& p : placed) ::unlink(p.c_str());
    for (std::size_t j = k; j < entries_.size(); ++j) {
      ::unlink(entries_[j].tmp.c_str());
      forget(reg.temporaries, entries_[j].tmp);
    }
    const std::string shown = e.shown;
    entries_.clear();
    if (err == EEXIST)
      throw InputError(shown,
                       "was made by another program while this command ran; nothing was replaced (use "
                       "--force to replace it)");
    throw OutputError(shown, std::string("cannot replace the file: ") + std::strerror(err));
  }
  // A folder made for these outputs holds them now: it is kept, whatever happens next.
  for (const Entry& e : entries_)
    for (std::size_t f = reg.folders.size(); f-- > 0;)
      if (inside(e.target, reg.folders[f])) reg.folders.erase(reg.folders.begin() + std::ptrdiff_t(f));
  reg.placed = reg.placed || !entries_.empty();
  entries_.clear();
}

void writeFileAtomically(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write) {
  OutputSet set;
  set.add(path, overwrite, write);
  set.commit();
}

OutputFolder::OutputFolder(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  const fs::path target(path);
  if (fs::exists(fs::symlink_status(target, ec))) {
    if (!fs::is_directory(target, ec)) throw InputError(path, "exists and is not a folder");
    return;
  }
  // Each missing level, from the outermost: only what this made is removed again.
  fs::path norm = target.lexically_normal();
  if (!norm.has_filename() && norm.has_parent_path()) norm = norm.parent_path();  // "scenes/"
  std::vector<fs::path> missing;
  for (fs::path p = norm; !p.empty() && !fs::exists(fs::symlink_status(p, ec)); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path() || !p.has_parent_path()) break;
  }
  Registry& reg = registry();
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    std::string why;
    {
      std::lock_guard<std::mutex> lock(reg.mutex);
      if (::mkdir(it->c_str(), 0777) == 0) {
        made_.push_back(it->string());
        reg.folders.push_back(it->string());
      } else if (const int err = errno;
                 err != EEXIST || !fs::is_directory(*it, ec)) {  // another run may just have made it
        why = std::strerror(err);
      }
    }
    if (!why.empty()) {
      removeMade();
      throw OutputError(path, "cannot create the folder: " + why);
    }
  }
}

void OutputFolder::removeMade() noexcept {
  Registry& reg = registry();
  std::lock_guard<std::mutex> lock(reg.mutex);
  // Deepest first, and only when empty: files another program put there meanwhile stay, and so
  // does the folder that holds them.
  for (auto it = made_.rbegin(); it != made_.rend(); ++it) {
    ::rmdir(it->c_str());
    forget(reg.folders, *it);
  }
  made_.clear();
}

OutputFolder::~OutputFolder() {
  removeMade();
}

void OutputFolder::keep() {
  Registry& reg = registry();
  std::lock_guard<std::mutex> lock(reg.mutex);
  for (const std::string& f : made_) forget(reg.folders, f);
  made_.clear();
}

bool removeUnfinishedOutputs() noexcept {
  Registry& reg = registry();
  // A thread stopped while holding the lock must not block the exit for ever.
  std::unique_lock<std::mutex> lock(reg.mutex, std::defer_lock);
  for (int i = 0; i < 200 && !lock.try_lock(); ++i) ::usleep(10000);
  for (const std::string& t : reg.temporaries) ::unlink(t.c_str());
  reg.temporaries.clear();
  for (auto it = reg.folders.rbegin(); it != reg.folders.rend(); ++it) ::rmdir(it->c_str());
  reg.folders.clear();
  // The lock stays taken until the process exits: no other thread can make a file or a folder after
  // the cleanup.
  if (lock.owns_lock()) lock.release();
  return reg.placed;
}

}  // namespace fg
