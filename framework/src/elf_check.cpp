#include "elf_check.h"

#include "ibrflow/fsutil.h"

#include <elf.h>

#include <cstring>
#include <stdexcept>
#include <vector>

namespace ibrflow::detail {
namespace {

#if defined(__x86_64__)
constexpr int kMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr int kMachine = EM_AARCH64;
#elif defined(__i386__)
constexpr int kMachine = EM_386;
#elif defined(__arm__)
constexpr int kMachine = EM_ARM;
#elif defined(__riscv)
constexpr int kMachine = EM_RISCV;
#elif defined(__powerpc64__)
constexpr int kMachine = EM_PPC64;
#else
constexpr int kMachine = -1;  // unknown host: the machine is not checked
#endif

#if __SIZEOF_POINTER__ == 8
using Ehdr = Elf64_Ehdr;
using Phdr = Elf64_Phdr;
constexpr unsigned char kClass = ELFCLASS64;
#else
using Ehdr = Elf32_Ehdr;
using Phdr = Elf32_Phdr;
constexpr unsigned char kClass = ELFCLASS32;
#endif

#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
constexpr unsigned char kData = ELFDATA2LSB;
#else
constexpr unsigned char kData = ELFDATA2MSB;
#endif

std::string machine_name(int m) {
  switch (m) {
    case EM_X86_64: return "x86-64";
    case EM_AARCH64: return "AArch64";
    case EM_386: return "i386";
    case EM_ARM: return "ARM";
    case EM_RISCV: return "RISC-V";
    case EM_PPC64: return "PowerPC64";
    case EM_PPC: return "PowerPC";
    case EM_S390: return "s390";
    case EM_MIPS: return "MIPS";
    default: return "machine " + std::to_string(m);
  }
}

// Reads exactly n bytes at `off`, or returns false at the end of the file.
bool read_at(const std::vector<char>& all, std::uintmax_t off, std::size_t n, void* out) {
  if (off > all.size() || n > all.size() - off) return false;
  std::memcpy(out, all.data() + off, n);
  return true;
}

}  // namespace

std::string elf_problem(const std::filesystem::path& file) {
  try {
    // Plugins are a few MB; 1 GiB is a bound, not an expectation.
    RegularFile f(file, std::uintmax_t(1) << 30);
    const std::uintmax_t size = f.size();
    std::vector<char> all(static_cast<std::size_t>(size));
    for (std::size_t got = 0; got < all.size();) {
      const std::size_t n = f.read(all.data() + got, all.size() - got);
      if (n == 0) {
        all.resize(got);
        break;
      }
      got += n;
    }
    Ehdr eh{};
    if (all.size() < EI_NIDENT || std::memcmp(all.data(), ELFMAG, SELFMAG) != 0)
      return "not an ELF shared library";
    const auto ident = reinterpret_cast<const unsigned char*>(all.data());
    if (ident[EI_CLASS] != kClass)
      return std::string("an ELF ") + (ident[EI_CLASS] == ELFCLASS32 ? "32" : "64") +
             "-bit library; this ibrflow is " + (kClass == ELFCLASS32 ? "32" : "64") + "-bit";
    if (ident[EI_DATA] != kData) return "an ELF library of the other byte order";
    if (!read_at(all, 0, sizeof eh, &eh))
      return "truncated: " + std::to_string(all.size()) + " bytes, shorter than an ELF header";
    if (kMachine >= 0 && eh.e_machine != kMachine)
      return "built for " + machine_name(eh.e_machine) + "; this ibrflow runs on " +
             machine_name(kMachine);
    if (eh.e_type != ET_DYN) return "an ELF file that is not a shared library";
    if (eh.e_phentsize != sizeof(Phdr) || eh.e_phnum == 0)
      return "corrupt ELF header (program header table)";
    const std::uintmax_t ph_end = std::uintmax_t(eh.e_phoff) + std::uintmax_t(eh.e_phnum) * sizeof(Phdr);
    if (ph_end > all.size())
      return "truncated: the program headers end at byte " + std::to_string(ph_end) +
             ", the file has " + std::to_string(all.size());
    for (unsigned i = 0; i < eh.e_phnum; ++i) {
      Phdr ph{};
      read_at(all, eh.e_phoff + std::uintmax_t(i) * sizeof(Phdr), sizeof ph, &ph);
      if (ph.p_type != PT_LOAD && ph.p_type != PT_DYNAMIC) continue;
      const std::uintmax_t end = std::uintmax_t(ph.p_offset) + ph.p_filesz;
      if (end < ph.p_offset || end > all.size())
        return "truncated: segment " + std::to_string(i) + " ends at byte " + std::to_string(end) +
               ", the file has " + std::to_string(all.size()) + " (an interrupted copy?)";
    }
    return {};
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

}  // namespace ibrflow::detail
