# gmm-tree: builds a valid tree from a GMM file or stdin, deterministically; errors are
# "gmm-tree: FILE: problem" with exit 1 (data) or 2 (usage), and never leave an output.
source "$(dirname "$0")/common.bash"
"$FIXTURES" .

gmm-tree model.gmm -o t.gtree 2>err.txt
gmm-info --validate t.gtree >out.txt
expect_grep 'gmm-tree' out.txt
gmm-info t.gtree >info.txt
expect_grep '^nodes: 73$' info.txt            # 2 * 37 - 1
expect_grep '^leaves: 37$' info.txt
expect_grep 'tree_pairing=symmetric-kl' info.txt
expect_grep 'pg=gmm-tree' info.txt
expect_grep 'pg=make-fixtures' info.txt        # the input's provenance chain is kept

# stdin to stdout, and any thread count: the same records.
cat model.gmm | gmm-tree -t 1 > t1.gtree
gmm-tree -t 2 model.gmm -o t2.gtree
gmm-info --dump csv t1.gtree > a.csv
gmm-info --dump csv t2.gtree > b.csv
gmm-info --dump csv t.gtree > c.csv
cmp a.csv b.csv
cmp a.csv c.csv

# Options reach the file.
gmm-tree --cost weighted-kl --eps-radiance 0.5 -k 4 model.gmm -o w.gtree
gmm-info w.gtree > w.txt
expect_grep 'tree_pairing=weighted-symmetric-kl' w.txt
expect_grep 'eps_l=0.5$' w.txt
expect_grep 'tree_neighbours=4' w.txt

# Errors.
expect_exit 1 gmm-tree photons-a.photons -o bad.gtree
expect_grep '^gmm-tree: .*photons-a.photons: is a photons file, expected gmm' err.txt
[ ! -e bad.gtree ] || fail "an output was left behind after an error"
expect_exit 1 gmm-tree no-such.gmm -o bad.gtree
expect_grep 'no-such.gmm: No such file or directory' err.txt
expect_exit 2 gmm-tree --neighbours 0 model.gmm
expect_exit 2 gmm-tree --cost nearest model.gmm
expect_exit 0 gmm-tree --help
expect_grep 'neighbours.*12' out.txt
expect_grep 'eps-relative.*0.001' out.txt
echo ok
