set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/test-vote-0.25/agreement_share_ant-dir___near-optimal.png"
set title "share of pruned entries decided by the agreement A, ant-dir / near-optimal"
set xlabel "step"
set ylabel "share of the prune set"
set key outside right
set grid
plot "results/unseen-study/test-vote-0.25/agreement_share_ant-dir___near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 3 notitle, "results/unseen-study/test-vote-0.25/agreement_share_ant-dir___near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 3 title "harmodt-f"
