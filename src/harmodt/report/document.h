// The report's document model: headings, paragraphs, tables and figures in the order they were
// added, written as OUT/report.md and OUT/report.html. Private to src/harmodt/report.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace harmodt::report {

class Document {
 public:
  // The first block added is the document's title (# / <h1>); later headings open sections.
  void Heading(const std::string& text);
  void Para(const std::string& text);
  // `rows[0]` is the header row. Cells may hold **bold** spans, as paragraphs may.
  void Table(std::vector<std::vector<std::string>> rows);
  // An image (`src`, relative to the output folder) with its caption.
  void Figure(const std::string& caption, const std::string& src);

  // The number of blocks so far: the index the next block gets.
  size_t size() const { return blocks_.size(); }
  // Every table cell of the blocks from `first` on that equals a key of `cells` becomes its value.
  void ReplaceCells(size_t first, const std::map<std::string, std::string>& cells);

  void WriteMarkdown(const std::string& path) const;
  // `title`: the page's <title>.
  void WriteHtml(const std::string& path, const std::string& title) const;

 private:
  struct Block {
    enum Kind { kHeading, kPara, kTable, kImage };
    Kind kind;
    std::string text;                            // heading, paragraph or image caption
    std::vector<std::vector<std::string>> rows;  // table: first row is the header
    std::string src;                             // image file
  };
  std::vector<Block> blocks_;
};

// A file-name part: letters, digits, '-' and '_' only, one '_' for each run of other characters
// ("mt10 / near-optimal" -> "mt10_near-optimal").
std::string FileSafe(const std::string& s);

}  // namespace harmodt::report
